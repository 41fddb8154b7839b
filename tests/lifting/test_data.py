import numpy as np
import pytest

from tgt_dataset.errors import TgtError
from tgt_dataset.params import build_params
from tgt_dataset.lifting.augment import rotation_matrices
from tgt_dataset.lifting.data import (IN_IDX, LOWER_IDX, NO_NOISE, MotionClip, Noise, Standardiser,
                                      complete_canonical, detector_2d, face_forward, make_views, normalise_2d,
                                      prepare_clip, read_motion_corpus, split_clips, upper_body_mode)
from tgt_dataset.skeletons import CANONICAL

from tgt_dataset.testing import gesture_motion

J = CANONICAL.index


def test_complete_canonical_fills_what_a_rig_lacks():
    p = gesture_motion(0.4, seed=0).astype(np.float64)
    p[:, J("neck")] = np.nan  # e.g. a BVH without a neck joint
    q, measured = complete_canonical(p)
    np.testing.assert_allclose(q[:, J("neck")], 0.5 * (p[:, J("l_shoulder")] + p[:, J("r_shoulder")]))
    assert not measured[:, J("neck")].any() and measured[:, J("l_wrist")].all()


def test_face_forward_undoes_a_turn():
    p = gesture_motion(0.4, seed=1).astype(np.float64)
    yaw = rotation_matrices(np.tile([0.0, 1.0, 0.0], (len(p), 1)), np.linspace(-2.5, 2.5, len(p)))
    turned = np.einsum("tij,tkj->tki", yaw, p)
    back = face_forward(turned)
    across = back[:, J("l_shoulder")] - back[:, J("r_shoulder")] + back[:, J("l_hip")] - back[:, J("r_hip")]
    assert np.allclose(across[:, 2], 0, atol=1e-9) and (across[:, 0] > 0).all()
    # the body's own shape is kept
    np.testing.assert_allclose(np.linalg.norm(back - back[:, :1], axis=-1), np.linalg.norm(p - p[:, :1], axis=-1))


def test_prepare_clip_makes_root_relative_canonical():
    p = gesture_motion(0.4, seed=2) + np.array([1.0, 0.9, -3.0], dtype=np.float32)
    clip = prepare_clip("c", "g", p, 25.0, space="camera_m")
    np.testing.assert_allclose(clip.positions[:, J("pelvis")], 0.0, atol=1e-6)
    with pytest.raises(TgtError, match="3D"):
        prepare_clip("c", "g", p[..., :2], 25.0, space="image_px")


def test_the_root_is_the_hip_midpoint_whatever_the_rig_calls_its_pelvis():
    p = gesture_motion(0.4, seed=2).astype(np.float64)
    kinect_like = p.copy()
    kinect_like[:, J("pelvis")] += np.array([0.0, 0.02, -0.035])  # spineBase: behind and above the hip joints
    a, b = prepare_clip("a", "g", p, 25.0), prepare_clip("b", "g", kinect_like, 25.0)
    np.testing.assert_allclose(a.positions, b.positions, atol=1e-5)
    mid = 0.5 * (b.positions[:, J("l_hip")] + b.positions[:, J("r_hip")])
    np.testing.assert_allclose(mid, 0.0, atol=1e-5)
    no_hips = kinect_like.copy()
    no_hips[:, [J("l_hip"), J("r_hip")]] = np.nan  # without hips the rig's own root stays
    c = prepare_clip("c", "g", no_hips, 25.0)
    np.testing.assert_allclose(c.positions[:, J("pelvis")], 0.0, atol=1e-6)
    assert len(c.positions) == len(p)


def test_normalise_2d_is_scale_and_shift_invariant():
    uv = np.random.default_rng(0).uniform(100, 600, size=(4, 13, 2))
    n1, origin, scale = normalise_2d(uv)
    n2, _, _ = normalise_2d(2.5 * uv + 40.0)
    np.testing.assert_allclose(n1, n2, atol=1e-9)
    np.testing.assert_allclose(n1[:, J("neck")], 0.0, atol=1e-12)
    d = np.linalg.norm(n1[:, [J("l_shoulder"), J("r_shoulder")]], axis=-1).mean(1)
    np.testing.assert_allclose(d, 1.0)
    uv[0, [J("l_shoulder"), J("r_shoulder")]] = np.nan
    with pytest.raises(TgtError, match="shoulder"):
        normalise_2d(uv)


def test_normalise_2d_without_neck_uses_shoulder_midpoint():
    uv = np.random.default_rng(1).uniform(100, 600, size=(2, 13, 2))
    uv[:, J("neck")] = np.nan
    _, origin, _ = normalise_2d(uv)
    np.testing.assert_allclose(origin, 0.5 * (uv[:, J("l_shoulder")] + uv[:, J("r_shoulder")]))


def test_detector_noise_options():
    uv = np.random.default_rng(0).uniform(100, 600, size=(400, 13, 2))
    rng = np.random.default_rng(1)
    clean = detector_2d(uv, rng, NO_NOISE)
    keep = [i for i in range(13) if i != J("spine")]
    np.testing.assert_array_equal(clean[:, keep], uv[:, keep])
    np.testing.assert_allclose(clean[:, J("spine")], 0.5 * (uv[:, J("pelvis")] + uv[:, J("neck")]))
    legs = detector_2d(uv, rng, Noise(0, 0, 0, 0, upper_body_prob=1.0))
    assert np.isnan(legs[:, LOWER_IDX]).all() and not np.isnan(legs[:, J("l_wrist")]).any()
    dropped = detector_2d(uv, rng, Noise(0, drop_prob=1.0, face_drop_prob=0, swap_prob=0, upper_body_prob=0))
    for j in ("neck", "l_shoulder", "r_shoulder"):  # the normaliser's references are never dropped
        assert not np.isnan(dropped[:, J(j)]).any()
    assert np.isnan(dropped[:, J("l_wrist")]).all()
    swapped = detector_2d(uv, rng, Noise(0, 0, 0, swap_prob=1.0, upper_body_prob=0))
    np.testing.assert_array_equal(swapped[:, J("l_wrist")], uv[:, J("r_wrist")])
    jitter = detector_2d(uv, rng, Noise(jitter_px=4.0, drop_prob=0, face_drop_prob=0, swap_prob=0, upper_body_prob=0))
    d = np.abs(jitter[:, keep] - uv[:, keep])
    assert 0.2 < d.mean() < 3.0
    with pytest.raises(TgtError):
        build_params(Noise, {"drop_prob": 2}, "noise")


def test_make_views_targets_are_root_relative_in_camera_axes():
    p = gesture_motion(2.0, seed=3).astype(np.float64)
    v = make_views(p, np.ones(p.shape[:2], bool), np.random.default_rng(0))
    np.testing.assert_allclose(v.target[:, J("pelvis")], 0.0, atol=1e-6)
    # rigid: bone lengths are those of the world poses
    np.testing.assert_allclose(np.linalg.norm(v.target[:, J("l_wrist")] - v.target[:, J("l_elbow")], axis=-1),
                               np.linalg.norm(p[:, J("l_wrist")] - p[:, J("l_elbow")], axis=-1), rtol=1e-5)
    # head above pelvis and the speaker's left on the image right, for frontal-ish cameras
    assert (v.target[:, J("head"), 1] > 0.4).all()
    assert (v.uv[:, J("l_shoulder"), 0] > v.uv[:, J("r_shoulder"), 0]).all()


def test_split_by_group_never_shares_a_group():
    clips = [MotionClip(f"c{i}", f"spk{i % 5}", np.zeros((3, 13, 3), np.float32), np.ones((3, 13), bool), 25.0)
             for i in range(15)]
    train, val = split_clips(clips, 0.2, seed=0)
    assert {c.group for c in train}.isdisjoint({c.group for c in val})
    assert len({c.group for c in val}) == 1 and len(train) + len(val) == 15
    one = [MotionClip("a", "g", np.zeros((10, 13, 3), np.float32), np.ones((10, 13), bool), 25.0)]
    tr, va = split_clips(one, 0.2, 0)
    assert len(tr[0].positions) == 8 and len(va[0].positions) == 2


def test_standardiser_round_trip_and_mean_fill():
    rng = np.random.default_rng(0)
    x, y = rng.normal(3, 2, (500, 22)), rng.normal(-1, 0.5, (500, 36))
    x[:, 4] = np.nan  # an input no training pose has
    s = Standardiser.fit(x, y)
    np.testing.assert_allclose(s.decode(s.outputs(y)), y, atol=1e-5)
    z = s.inputs(x)
    assert np.isfinite(z).all() and np.allclose(z[:, 4], 0)
    s2 = Standardiser.from_dict(s.as_dict())
    np.testing.assert_allclose(s2.in_mean, s.in_mean)


def test_upper_body_mode_uses_leg_confidence():
    uv = np.random.default_rng(0).uniform(100, 600, size=(10, 13, 2))
    conf = np.ones((10, 13))
    conf[:, LOWER_IDX] = 0.3
    out, on = upper_body_mode(uv, conf, 0.5)
    assert on and np.isnan(out[:, LOWER_IDX]).all() and not np.isnan(out[:, J("neck")]).any()
    out, on = upper_body_mode(uv, np.ones((10, 13)), 0.5)
    assert not on and np.isfinite(out).all()


def test_read_motion_corpus(motion_corpus):
    clips = read_motion_corpus(motion_corpus)
    assert len(clips) == 3 and len({c.group for c in clips}) == 3
    assert clips[0].positions.shape == (150, 13, 3)
    assert len(IN_IDX) == 11


def test_keep_2d_xy_takes_seen_joints_from_the_2d_and_depth_from_the_network():
    from tgt_dataset.lifting.data import backproject_2d, keep_2d_xy
    p = gesture_motion(0.4, seed=7).astype(np.float64)
    v = make_views(p, np.ones(p.shape[:2], bool), np.random.default_rng(0))
    mean = v.target.mean(0)
    net = v.target + np.random.default_rng(1).normal(0, 0.05, v.target.shape)  # a "network" guess
    out = keep_2d_xy(net, v.uv, mean)
    base = backproject_2d(v.uv, mean, "longest")
    np.testing.assert_allclose(out[..., 2], net[..., 2])
    np.testing.assert_allclose(out[:, J("l_wrist"), :2], base[:, J("l_wrist"), :2])
    np.testing.assert_allclose(out[:, J("spine")], net[:, J("spine")])  # not a detector joint
    uv = v.uv.copy()
    uv[:, [J("pelvis"), J("l_hip"), J("r_hip")]] = np.nan  # legs out of frame
    out = keep_2d_xy(net, uv, mean)
    np.testing.assert_allclose(out[:, J("neck"), :2], net[:, J("neck"), :2])  # anchored on the network's neck
    base = backproject_2d(uv, mean, "longest")  # no 2D pelvis: the shoulders' scale
    np.testing.assert_allclose(base, backproject_2d(uv, mean, "shoulders"))
    rel = base - base[:, J("neck"):J("neck") + 1]
    np.testing.assert_allclose(out[:, J("l_wrist"), :2] - out[:, J("neck"), :2], rel[:, J("l_wrist"), :2])


def test_trunk_scale_undoes_the_shoulders_foreshortening_of_a_turned_speaker():
    from tgt_dataset.lifting.cameras import CameraRanges
    from tgt_dataset.lifting.data import backproject_2d, metres_per_unit

    p = gesture_motion(0.4, seed=3).astype(np.float64)
    trunk = np.linalg.norm(p[:, J("neck")] - p[:, J("pelvis")], axis=-1)
    mean = p.mean(0)
    errors = {}
    for yaw in (0.0, 40.0):
        ranges = CameraRanges(yaw_deg=(yaw, yaw), roll_deg=(0.0, 0.0))
        v = make_views(p, np.ones(p.shape[:2], bool), np.random.default_rng(0), ranges)
        for scale in ("shoulders", "longest"):
            b = backproject_2d(v.uv, mean, scale)
            errors[yaw, scale] = np.median(np.abs(np.linalg.norm(b[:, J("neck"), :2], axis=-1) / trunk - 1))
        assert (metres_per_unit(v.uv, mean, "longest") <= metres_per_unit(v.uv, mean, "shoulders") + 1e-12).all()
    assert errors[40.0, "shoulders"] > 0.15  # turned 40 deg: the shoulders look ~25% narrower, the trunk longer
    assert errors[40.0, "longest"] < 0.06 and errors[0.0, "longest"] < 0.06
    with pytest.raises(TgtError, match="scale must be"):
        metres_per_unit(v.uv, mean, "ears")
