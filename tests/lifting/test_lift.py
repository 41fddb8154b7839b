import numpy as np
import pytest

from tgt_dataset.errors import TgtError
from tgt_dataset.ingest.kinect import read_kinect_csv
from tgt_dataset.lifting.export import kinect_csv
from tgt_dataset.lifting.lift import LiftParams, canonical_2d, lift_clip, weak_perspective_error
from tgt_dataset.skeletons import CANONICAL, flip_kinect_axes, get_skeleton, to_canonical

from tgt_dataset.testing import body25_view, gesture_motion

J = CANONICAL.index


def test_weak_perspective_error_by_hand():
    p = gesture_motion(0.2, seed=0).astype(np.float64)
    uv = 300.0 * np.stack([p[..., 0], -p[..., 1]], -1) + [640.0, 400.0]
    np.testing.assert_allclose(weak_perspective_error(p, uv), 0.0, atol=1e-9)
    moved = uv.copy()
    moved[:, 0] += [3.0, 4.0]  # one joint off by 5 px: the fit spreads it, the mean error stays below 5
    e = weak_perspective_error(p, moved)
    assert (e > 0.3).all() and (e < 5.0).all()
    few = np.full_like(uv, np.nan)
    few[:, 0] = uv[:, 0]
    assert np.isnan(weak_perspective_error(p, few)).all()


def test_canonical_2d_confidence_is_the_weakest_source():
    b25 = get_skeleton("openpose_body25")
    pos = np.random.default_rng(0).uniform(0, 500, (3, 25, 2)).astype(np.float32)
    conf = np.full((3, 25), 0.9, np.float32)
    conf[:, b25.index("LEar")] = 0.2
    uv, c = canonical_2d(pos, conf, "openpose_body25")
    assert uv.shape == (3, 13, 2)
    assert np.allclose(c[:, J("head")], 0.2) and np.allclose(c[:, J("nose")], 0.9)
    with pytest.raises(TgtError, match="cannot lift"):
        canonical_2d(pos, conf, "kinect_v2")


def _view(seconds=3.0, seed=0, legs_conf=0.9):
    pos = gesture_motion(seconds, seed=seed)
    uv25, conf25 = body25_view(pos, seed=seed, legs_conf=legs_conf)
    return pos, *canonical_2d(uv25, conf25, "openpose_body25")


def test_lift_clip_outputs_and_report(tiny_lifter):
    lifter, _ = tiny_lifter
    pos, uv, conf = _view()
    res = lift_clip(lifter, uv, conf)
    assert res.positions.shape == (75, 13, 3) and np.isfinite(res.positions).all()
    np.testing.assert_allclose(res.positions[:, J("pelvis")], 0.0)
    r = res.report
    assert r["frames"] == 75 and r["lost_frames"] == 0 and not r["upper_body"]
    # the head (ears) is seen; nothing should need filling on a clean view
    assert r["filled_fraction"] < 0.05
    assert 0 < r["reprojection_px"] < 60


def test_outliers_are_replaced_and_counted(tiny_lifter):
    lifter, _ = tiny_lifter
    _, uv, conf = _view(seed=1)
    clean = lift_clip(lifter, uv, conf)
    bad = uv.copy()
    bad[40, J("l_wrist")] += [250.0, -250.0]  # a detector glitch
    res = lift_clip(lifter, bad, conf)
    assert res.report["outliers_2d"] >= 1 and res.filled[40, J("l_wrist")]
    # the glitch does not reach the 3D: the frame matches the clean lift
    assert np.linalg.norm(res.positions[40, J("l_wrist")] - clean.positions[40, J("l_wrist")]) < 0.05


def test_upper_body_mode_and_lost_frames(tiny_lifter):
    lifter, _ = tiny_lifter
    _, uv, conf = _view(seed=2, legs_conf=0.2)
    uv[10:30, [J("neck"), J("l_shoulder"), J("r_shoulder")]] = np.nan  # longer than max_gap
    res = lift_clip(lifter, uv, conf, LiftParams(max_gap=5))
    assert res.report["upper_body"]
    assert res.filled[:, J("l_hip")].all() and res.filled[:, J("pelvis")].all()
    assert res.report["lost_frames"] == 20  # a 20-frame gap is longer than max_gap: not interpolated
    lost = np.isnan(res.positions).any(axis=(1, 2))
    assert lost.sum() == res.report["lost_frames"] and res.filled[lost].all()


def test_kinect_export_round_trip(tmp_path):
    pos = gesture_motion(1.0, seed=3)
    filled = np.zeros((25, 13), bool)
    filled[5:8, J("l_wrist")] = True
    path = tmp_path / "k.csv"
    path.write_text(kinect_csv(pos, filled, 25.0, depth_m=2.5))
    cap = read_kinect_csv(path)
    assert cap.n_frames == 25 and cap.positions.shape == (25, 25, 3)
    np.testing.assert_allclose(cap.timestamps_ms[:3], [0, 40, 80])
    k = get_skeleton("kinect_v2").index
    assert (cap.states[5:8, k("wristL")] == 1).all() and (cap.states[0, k("wristL")] == 2)
    assert (cap.states[:, k("kneeL")] == 0).all()  # no legs below the hips
    back = to_canonical(flip_kinect_axes(cap.positions), "kinect_v2")
    back[..., 2] += 2.5
    for j in ("pelvis", "spine", "neck", "head", "l_wrist", "r_elbow", "l_hip"):
        np.testing.assert_allclose(back[:, J(j)], pos[:, J(j)], atol=2e-6)
    # no nose-in-the-neck quirk: Kinect's head is the head, its neck lies between spineShoulder and head
    kin = flip_kinect_axes(cap.positions)
    kin[..., 2] += 2.5
    np.testing.assert_allclose(kin[:, k("neck")], 0.5 * (pos[:, J("neck")] + pos[:, J("head")]), atol=2e-6)
    assert np.linalg.norm(kin[:, k("head")] - pos[:, J("nose")], axis=-1).min() > 0.05
    assert path.read_text().splitlines()[0].endswith(",")


def test_yoon_8_joints_lift_in_upper_body_mode(tiny_lifter):
    lifter, _ = tiny_lifter
    pos = gesture_motion(2.0, seed=4)
    uv25, conf25 = body25_view(pos, seed=4)
    b25 = get_skeleton("openpose_body25")
    yoon = get_skeleton("yoon_8")
    cols = [b25.index(n) for n in yoon.joint_names]
    uv, conf = canonical_2d(uv25[:, cols], conf25[:, cols], "yoon_8")
    assert np.isnan(uv[:, J("pelvis")]).all() and np.isnan(uv[:, J("head")]).all()
    res = lift_clip(lifter, uv, conf)
    assert res.report["upper_body"] and res.report["lost_frames"] == 0
    assert np.isfinite(res.positions).all() and res.filled[:, J("head")].all()
