import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parent))

import library_factory  # noqa: E402


@pytest.fixture(scope="session")
def factory():
    return library_factory


@pytest.fixture(scope="session")
def corpus_dir(tmp_path_factory):
    return library_factory.write_test_corpus(tmp_path_factory.mktemp("lib") / "corpus",
                                             library_factory.make_corpus_data(seed=0))


@pytest.fixture(scope="session")
def built(tmp_path_factory, corpus_dir):
    """All three libraries of the test corpus, with the word-hash embedder; -> (out dir, stats)."""
    from library_build.imagistic import ImagisticParams
    from library_build.stage import build_libraries

    out = tmp_path_factory.mktemp("lib") / "libraries"
    stats = build_libraries(corpus_dir, out, embed=library_factory.hash_embed,
                            imagistic=ImagisticParams(k_min=2, k_max=12), progress=False)
    return out, stats


@pytest.fixture(scope="session")
def libs(built):
    from library_build.library import load_libraries

    return load_libraries(built[0], embed=library_factory.hash_embed)
