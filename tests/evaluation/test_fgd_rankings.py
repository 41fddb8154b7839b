"""The FGD ranking check of `tgt eval motion` (fgd_seeds): every system's FGD under each extractor, the order
each gives, and whether they agree."""

import shutil

import numpy as np
import pytest

from evaluation.fgd import FGDModel
from evaluation.fgd_extractor import PACKAGED_DIR, resolve_seeds
from evaluation.stage import fgd_rankings, rankings_text
from tgt_dataset.errors import InputError
from tgt_dataset.testing.poses import gesture_motion


def test_rankings_order_systems_by_each_extractor_and_say_whether_they_agree():
    model = FGDModel.load(PACKAGED_DIR)
    truth = [gesture_motion(seconds=4.0, seed=k) for k in range(4)]
    rng = np.random.default_rng(0)
    systems = {"ours": [m + rng.normal(0, 0.003, m.shape) for m in truth],
               "random": [gesture_motion(seconds=4.0, seed=100 + k, size=1.6) for k in range(4)],
               "robot": [np.repeat(m[:1], len(m), axis=0) for m in truth]}
    r = fgd_rankings(truth, systems, [("a", model), ("b", model)])
    assert r["same_order"] and r["same_order_of_systems"] and r["ours_below_random"] == 2
    assert r["extractors"][0]["ranking"][0] == "ours"
    text = rankings_text({"speech": r})
    assert "speech, a: ours" in text
    assert "the same order under all 2 extractors: yes (the systems without the noise floor: yes)" in text


def test_seed_folders_are_found_and_a_bad_one_is_refused(tmp_path):
    root = tmp_path / "seeds"
    shutil.copytree(PACKAGED_DIR, root / "seed_1")
    (root / "notes").mkdir()
    assert resolve_seeds(str(root)) == [root / "seed_1"]
    assert resolve_seeds(None) == [] and resolve_seeds("null") == []
    with pytest.raises(InputError, match="fgd_seeds"):
        resolve_seeds(str(tmp_path / "nowhere"))
