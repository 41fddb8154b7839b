import numpy as np

from library_build.features import (bone_directions, feature_matrix, mirror_directions, stroke_region,
                                    trajectory_features, wrist_positions)
from tgt_dataset.testing.poses import REST_ANGLES, interpolate_keys, pose_arms


def arm_motion(n, yaw=0.0, speed_profile=None):
    """Right forearm sweeps from hanging to forward-up; the profile sets how fast along the way."""
    u = np.linspace(0, 1, n) if speed_profile is None else speed_profile(np.linspace(0, 1, n))
    ang = np.repeat(REST_ANGLES[None], n, axis=0).copy()
    ang[:, 1, 0] = 175 - 120 * u
    ang[:, 0, 1] = -40 * u
    return pose_arms(ang, yaw)


def test_features_ignore_facing_position_and_size():
    m = arm_motion(30)
    turned = arm_motion(30, yaw=35.0)
    moved = m * 1.3 + np.array([0.5, 0.0, -2.0], np.float32)
    d = bone_directions(m)
    assert np.allclose(np.linalg.norm(d, axis=-1), 1.0)
    assert np.allclose(d, bone_directions(turned), atol=1e-5)
    assert np.allclose(d, bone_directions(moved), atol=1e-5)
    w = wrist_positions(m)
    assert w.shape == (30, 2, 3)
    assert np.allclose(w, wrist_positions(turned), atol=1e-5) and np.allclose(w, wrist_positions(moved), atol=1e-5)
    # hanging left wrist (5 degrees forward of straight down): one arm length from the shoulder, which sits
    # half a shoulder width (0.18 m) to the left of the midpoint; units of the 0.53 m arm
    t = np.radians(5.0)
    assert np.allclose(w[0, 1], [np.sin(t), 0.18 / 0.53, -np.cos(t)], atol=1e-3)


def test_stroke_region_drops_preparation_and_retraction():
    n = 60
    keys = np.stack([REST_ANGLES, [[100, -30], [60, -30], [175, 0], [175, 0]],
                     [[100, -60], [60, -60], [175, 0], [175, 0]], REST_ANGLES])
    ang = interpolate_keys(keys, np.array([0.0, 20.0, 40.0, 59.0]), n)  # prep, stroke, retraction
    w = wrist_positions(pose_arms(ang))
    r = stroke_region(w, 0.7)
    assert 12 <= r.start <= 20 and 40 <= r.stop <= 48  # about frames 20..40, where the stroke runs
    assert stroke_region(w, 0.0) == slice(0, n)


def test_arclength_features_ignore_timing_but_time_features_do_not():
    even = arm_motion(40)
    late = arm_motion(70, speed_profile=lambda u: u ** 3)  # slow start, longer
    fa, fb = trajectory_features(even, crop=0), trajectory_features(late, crop=0)
    ta, tb = (trajectory_features(even, parametrisation="time", crop=0),
              trajectory_features(late, parametrisation="time", crop=0))
    assert np.linalg.norm(fa - fb) < 0.25 * np.linalg.norm(ta - tb)
    other = pose_arms(np.repeat(np.array([[175, 0], [175, 0], [175, 0], [60, 60]], float)[None], 40, 0))
    assert np.linalg.norm(fa - trajectory_features(other, crop=0)) > 5 * np.linalg.norm(fa - fb)


def test_mirroring_maps_a_left_hand_gesture_onto_the_right():
    right = arm_motion(30)
    left = right.copy()
    # mirror the skeleton: swap sides and negate x (the speaker's left/right axis)
    swap = np.arange(13)
    swap[[5, 6, 7, 8, 9, 10, 11, 12]] = [8, 9, 10, 5, 6, 7, 12, 11]
    left = right[:, swap] * np.array([-1, 1, 1], np.float32)
    assert np.allclose(mirror_directions(bone_directions(left)), bone_directions(right), atol=1e-5)
    for rep in ("wrists", "bones"):
        fr = trajectory_features(right, mirror="dominant", representation=rep)
        fl = trajectory_features(left, mirror="dominant", representation=rep)
        assert np.allclose(fr, fl, atol=1e-5)
        assert not np.allclose(trajectory_features(right, representation=rep),
                               trajectory_features(left, representation=rep), atol=1e-2)


def test_feature_matrix_shape():
    f = feature_matrix([arm_motion(20), arm_motion(50)], steps=8)
    assert f.shape == (2, 8 * 6) and f.dtype == np.float32 and np.isfinite(f).all()
    assert feature_matrix([arm_motion(20)], steps=8, representation="bones").shape == (1, 8 * 12)
