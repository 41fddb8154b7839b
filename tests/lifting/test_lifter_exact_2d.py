"""Exact 2D through the packaged lifter's `tgt lift` chain (issue 27, deliverable 5): what the 2D already fixes
(the x, y of every seen joint, and the motion's fast strokes), the chain keeps; only depth is the network's."""

from __future__ import annotations

import numpy as np
import pytest

from tgt_dataset.lifting.cameras import CameraRanges
from tgt_dataset.lifting.data import keep_2d_xy
from tgt_dataset.lifting.lift import LiftParams, lift_clip
from tgt_dataset.lifting.model import Lifter
from tgt_dataset.lifting.packaged import packaged_lifter_dir
from tgt_dataset.lifting.temporal import project_windows
from tgt_dataset.skeletons import CANONICAL
from tgt_dataset.testing import gesture_motion

J = CANONICAL.index


@pytest.fixture(scope="module")
def packaged() -> Lifter:
    return Lifter.load(packaged_lifter_dir(), "cpu")


def _exact_2d(pos: np.ndarray, seed: int = 0) -> np.ndarray:
    """One held-out-style camera, exact projection (no detector): canonical (T, 13, 2) px."""
    uv, _ = project_windows(np.asarray(pos, np.float64)[None], np.random.default_rng(seed), CameraRanges())
    return uv[0]


def _stroke(fps: float = 25.0) -> tuple[np.ndarray, int]:
    """Smooth gesturing with one fast stroke: the right wrist 12 cm sideways within a frame at 2 s (3 m/s)."""
    pos = gesture_motion(4.0, fps=fps, seed=3)
    k = int(2 * fps)
    pos[k:, J("r_wrist"), 0] -= 0.12
    return pos, k


def test_exact_2d_is_not_cut_as_outliers_but_a_detectors_is(packaged):
    pos, k = _stroke()
    uv = _exact_2d(pos)
    exact = lift_clip(packaged, uv, None)  # no confidence: exact, 1
    assert exact.report["outliers_2d"] == 0  # before issue 27 the stroke was cut out as a 2D glitch
    assert not exact.filled[k - 1:k + 1, J("r_wrist")].any()
    step = exact.positions[k, J("r_wrist"), 0] - exact.positions[k - 1, J("r_wrist"), 0]
    assert step < -0.08  # the stroke is in the 3D (the truth: -0.12 m plus the gesture's own motion)
    # the same 2D from a detector (confidence below 1): its jumps are still tested and repaired
    detector = lift_clip(packaged, uv, np.full(uv.shape[:2], 0.9))
    assert detector.report["outliers_2d"] >= 1 and detector.filled[k - 1:k + 1, J("r_wrist")].any()
    # and the old behaviour is one option away
    assert lift_clip(packaged, uv, None, LiftParams(exact_confidence=2.0)).report["outliers_2d"] >= 1


def test_exact_2d_of_real_motion_keeps_every_seen_joints_x_y(packaged, realdata):
    """The DME example (real mocap, never in training) seen exactly: the chain's x, y of every seen joint are the
    2D's (no 2D outlier cut, and the 3D repair moves depth only)."""
    from tgt_dataset.lifting.evaluate import read_eval_motion

    clip = read_eval_motion(realdata / "mocap" / "dme_blender_example.bvh")[0]
    pos = clip.positions[::5].astype(np.float64)  # 120 -> 24 fps, as `tgt eval lifter` thins it
    uv = _exact_2d(pos, seed=20240)
    res = lift_clip(packaged, uv, None, fps=clip.fps / 5)
    ref = keep_2d_xy(res.positions.astype(np.float64), uv, packaged.mean_pose)
    seen = [J(n) for n in ("neck", "head", "nose", "l_shoulder", "l_elbow", "l_wrist", "r_shoulder", "r_elbow",
                           "r_wrist", "l_hip", "r_hip")]
    assert res.report["outliers_2d"] == 0
    np.testing.assert_allclose(res.positions[:, seen, :2], ref[:, seen, :2], atol=1e-5)


def test_a_rate_within_tolerance_goes_into_the_network_as_it_is(packaged):
    """24 fps (120-fps mocap thinned by 5) is 4 % off the lifter's 25: lifted as it is, the chain's depth is the
    network's own; resampling it to 25 and back low-passed it (before issue 27)."""
    pos = gesture_motion(4.0, fps=24.0, seed=4)
    uv = _exact_2d(pos, seed=1)
    own = packaged.predict_sequence(uv, None)
    res = lift_clip(packaged, uv, None, fps=24.0)
    np.testing.assert_allclose(res.positions[:, 1:], own[:, 1:], atol=1e-5)
    resampled = lift_clip(packaged, uv, None, LiftParams(model_rate_tolerance=0.02), fps=24.0)
    assert np.abs(resampled.positions[:, 1:, 2] - own[:, 1:, 2]).max() > 1e-3
