"""Real motion capture nobody here wrote (../shared/realdata)."""

import numpy as np
import pytest

from tgt_dataset.errors import InputError
from tgt_dataset.lifting.evaluate import evaluate_lifter, read_eval_motion
from tgt_dataset.skeletons import CANONICAL

J = CANONICAL.index
CAPTURES = ("Ges01_wavehand", "Ges02_balancinghands", "Ges03_drawlines")


@pytest.mark.parametrize("name", CAPTURES)
def test_kinect_captures_become_forward_facing_clips(realdata, name):
    clip = read_eval_motion(realdata / "kinect_laban" / "captures" / f"{name}.csv")[0]
    assert 150 <= len(clip.positions) <= 213 and 29 < clip.fps < 32
    p = clip.positions
    np.testing.assert_allclose(p[:, J("pelvis")], 0.0, atol=1e-6)
    assert (p[:, J("head"), 1] > 0.5).all()  # upright, y up
    assert (p[:, J("l_shoulder"), 0] > p[:, J("r_shoulder"), 0]).all()  # faces +z: its left is +x
    assert not clip.measured[:, J("nose")].any()  # Kinect has no nose


def test_a_plain_folder_of_captures_is_read_file_by_file(realdata, tmp_path):
    clips = read_eval_motion(realdata / "kinect_laban" / "captures")
    assert [c.name for c in clips] == list(CAPTURES)
    with pytest.raises(InputError, match="neither a corpus artifact"):
        read_eval_motion(tmp_path)


def test_eval_on_real_kinect_runs(realdata, tiny_lifter):
    lifter, _ = tiny_lifter
    clips = [read_eval_motion(realdata / "kinect_laban" / "captures" / f"{n}.csv")[0] for n in CAPTURES]
    res = evaluate_lifter(lifter, clips, max_poses=300)
    assert "nose" not in res.joints and "l_wrist" in res.joints
    for m in res.mpjpe_mm:
        assert 5 < res.mpjpe_mm[m] < 1000
        # the similarity fit minimises squared error, not the mean norm: for a constant pose it can be worse
        if m != "mean pose":
            assert res.p_mpjpe_mm[m] <= res.mpjpe_mm[m] + 1e-6, (m, res.mpjpe_mm, res.p_mpjpe_mm)
        assert np.isfinite(res.mpjve_mm[m]) and res.mpjve_mm[m] > 0
    assert res.jerk_ratio["mean pose"] == 0.0 and res.true_jerk > 0


@pytest.mark.slow
def test_synthetic_only_lifter_beats_both_references_on_real_kinect(realdata, tmp_path):
    """The issue's check, small: train on `tgt synth` only, score on real Kinect captures (minutes)."""
    import subprocess
    import sys
    from pathlib import Path

    from tgt_dataset.lifting.data import read_motion_corpus, split_clips
    from tgt_dataset.lifting.train import TrainParams, train_lifter

    tgt = Path(sys.executable).parent / "tgt"
    subprocess.run([str(tgt), "synth", f"out={tmp_path / 'synth'}", "talks=4", "seed=0", "progress=false"],
                   check=True, capture_output=True)
    train, val = split_clips(read_motion_corpus(tmp_path / "synth" / "corpus"), 0.2, 0)
    lifter, _ = train_lifter(train, val, TrainParams(hidden=512, steps_per_epoch=300, max_epochs=10, patience=3),
                             progress=False)
    kinect = read_eval_motion(realdata / "kinect_laban" / "captures")  # a plain folder of captures
    bvh = [c for n in ("pymo_AV_8Walk_Meredith_HVHA_Rep1", "dme_blender_example")
           for c in read_eval_motion(realdata / "mocap" / f"{n}.bvh")]
    for clips in (kinect, bvh):
        res = evaluate_lifter(lifter, clips)
        print({m: (round(res.mpjpe_mm[m], 1), round(res.p_mpjpe_mm[m], 1)) for m in res.mpjpe_mm})
        for ref in ("mean pose", "2D + mean depth"):
            assert res.mpjpe_mm["lifter"] < res.mpjpe_mm[ref]
            assert res.p_mpjpe_mm["lifter"] < res.p_mpjpe_mm[ref]
