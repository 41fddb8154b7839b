import pytest

from tgt_dataset.testing import LIBRARY_CORPUS, hash_embed, tiny_corpus


@pytest.fixture(scope="session")
def corpus_dir(tmp_path_factory):
    return tiny_corpus(tmp_path_factory.mktemp("lib") / "corpus", **LIBRARY_CORPUS)


@pytest.fixture(scope="session")
def built(tmp_path_factory, corpus_dir):
    """All three libraries of the test corpus, with the word-hash embedder; -> (out dir, stats)."""
    from library_build.imagistic import ImagisticParams
    from library_build.stage import build_libraries

    out = tmp_path_factory.mktemp("lib") / "libraries"
    stats = build_libraries(corpus_dir, out, embed=hash_embed, imagistic=ImagisticParams(k_min=2, k_max=12),
                            progress=False)
    return out, stats


@pytest.fixture(scope="session")
def libs(built):
    from library_build.library import load_libraries

    return load_libraries(built[0], embed=hash_embed)
