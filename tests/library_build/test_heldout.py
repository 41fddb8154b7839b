"""Libraries record the segments they were cut from, and an evaluation refuses any it would score."""

import pytest

from library_build.heldout import SEGMENTS_FILE, check_held_out, fingerprint, seen_keys
from library_build.imagistic import ImagisticParams
from library_build.library import load_libraries, read_manifest
from library_build.stage import build_libraries
from tgt_dataset.corpus import read_corpus
from tgt_dataset.errors import InputError, TgtError
from tgt_dataset.testing import LIBRARY_CORPUS, hash_embed, tiny_corpus


def split_corpus(path, seed):
    """The library corpus with every fourth segment in the test split."""
    return tiny_corpus(path, **{**LIBRARY_CORPUS, "splits": ("train", "train", "train", "test"), "seed": seed})


@pytest.fixture(scope="module")
def split_built(tmp_path_factory):
    root = tmp_path_factory.mktemp("heldout")
    corpus = split_corpus(root / "corpus", seed=0)
    out = root / "libraries"
    build_libraries(corpus, out, embed=hash_embed, imagistic=ImagisticParams(k_min=2, k_max=6),
                    progress=False)
    return root, corpus, out


def test_default_split_is_train_and_recorded(split_built):
    _, corpus, out = split_built
    c = read_corpus(corpus)
    test_ids = set(c.segments_df.loc[c.segments_df["split"] == "test", "id"])
    assert read_manifest(out)["split"] == "train"
    libs = load_libraries(out, embed=hash_embed)
    for name in ("imagistic", "beat", "no_gesture"):
        assert not set(getattr(libs, name).entries["segment"]) & test_ids, name
    import json

    rec = json.loads((out / SEGMENTS_FILE).read_text())
    assert set(rec["segments"]) == set(c.segments_df["id"]) - test_ids and len(rec["keys"]) == len(rec["segments"])


def test_eval_refuses_seen_segments_and_accepts_held_out_ones(split_built, tmp_path):
    root, corpus, out = split_built
    c = read_corpus(corpus)
    train_ids = list(c.segments_df.loc[c.segments_df["split"] == "train", "id"])
    test_ids = list(c.segments_df.loc[c.segments_df["split"] == "test", "id"])
    assert check_held_out(c, test_ids, {"libraries": ("libraries", out)}) == {"libraries": len(train_ids)}
    with pytest.raises(InputError, match=r"libraries: the provenance of the libraries holds 1 of the 2 evaluated segments"):
        check_held_out(c, [test_ids[0], train_ids[0]], {"libraries": ("libraries", out)})
    # another corpus reusing the ids with other words: nothing seen
    other = read_corpus(split_corpus(tmp_path / "other", seed=5))
    assert check_held_out(other, train_ids, {"libraries": ("libraries", out)})["libraries"] == len(train_ids)
    assert fingerprint("a", "x  y") == fingerprint("a", "x y") != fingerprint("b", "x y")


def test_unrecorded_artifacts_are_refused_and_bad_splits_named(split_built, tmp_path):
    _, corpus, _ = split_built
    (tmp_path / "old").mkdir()
    with pytest.raises(InputError, match="records no segments.json"):
        seen_keys(tmp_path / "old", "libraries")
    with pytest.raises(TgtError, match="split='dev'"):
        build_libraries(corpus, tmp_path / "x", embed=hash_embed, progress=False, split="dev")


def test_text_models_record_the_segments_they_saw(split_built, tmp_path):
    """The classifier records its train and validation segments; an evaluation of one of them is refused."""
    import json

    from training.loop import TrainSettings
    from training.train import train_classifier

    _, corpus, _ = split_built
    train_classifier(corpus, tmp_path / "clf", encoder="tiny", settings=TrainSettings(epochs=1, progress=False))
    rec = json.loads((tmp_path / "clf" / SEGMENTS_FILE).read_text())
    c = read_corpus(corpus)
    assert rec["split"] == "train+val" and set(rec["segments"]) <= set(c.segments_df["id"])
    seen = rec["segments"][0]
    with pytest.raises(InputError, match="provenance of the classifier holds 1 of the 1"):
        check_held_out(c, [seen], {"classifier": ("classifier", tmp_path / "clf")})
