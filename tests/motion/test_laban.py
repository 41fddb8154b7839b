"""Labanotation per frame on hand-made arrays: body frame, directions, levels, boundaries."""

import numpy as np
import pytest

from tgt_dataset.motion.laban import (CANONICAL_JOINTS, DIRECTIONS, FORWARD_NORMAL, KINECT_JOINTS, LIMBS,
                                      PLACE_HIGH, PLACE_LOW, STATES, UNKNOWN, body_frame, labanotation,
                                      labanotation_from_positions, quantize, state_code, state_symbol)

# A speaker in canonical axes: +x left, +y up, +z forward.
SL, SR, SM = np.array([0.18, 1.45, 0.0]), np.array([-0.18, 1.45, 0.0]), np.array([0.0, 1.2, 0.0])
UNIT = {"forward": [0, 0, 1], "back": [0, 0, -1], "left": [1, 0, 0], "right": [-1, 0, 0],
        "up": [0, 1, 0], "down": [0, -1, 0]}


def arms(right_upper, right_fore, left_upper, left_fore, n=1):
    """Joint tracks for arms whose segments point along the given unit vectors."""
    er = SR + 0.3 * np.asarray(right_upper, float)
    wr = er + 0.25 * np.asarray(right_fore, float)
    el = SL + 0.3 * np.asarray(left_upper, float)
    wl = el + 0.25 * np.asarray(left_fore, float)
    rep = lambda v: np.repeat(np.asarray(v, float)[None], n, axis=0)  # noqa: E731
    return [rep(v) for v in (SL, SR, SM, el, er, wl, wr)]


def codes_of(*dirs):
    return labanotation(*arms(*[UNIT[d] if isinstance(d, str) else d for d in dirs]))[0]


def test_body_frame_axes():
    f = body_frame(SL, SR, SM)
    np.testing.assert_allclose(f, [[0, 0, 1], [1, 0, 0], [0, 1, 0]], atol=1e-12)


def test_kinect_camera_space_frame():
    # Kinect camera space: the speaker faces the sensor, so their left is -x and their forward is -z.
    f = body_frame([-0.18, 0.13, 2.65], [0.17, 0.13, 2.66], [0.0, -0.06, 2.68])
    assert f[0, 2] < -0.99 and f[1, 0] < -0.99 and f[2, 1] > 0.99


def test_straight_directions():
    c = codes_of("forward", "up", "down", "left")
    assert [state_symbol(x) for x in c] == [("Forward", "Normal"), ("Place", "High"), ("Place", "Low"),
                                            ("Left", "Normal")]
    c = codes_of("right", "back", "left", "forward")
    assert [state_symbol(x) for x in c] == [("Right", "Normal"), ("Backward", "Normal"), ("Left", "Normal"),
                                            ("Forward", "Normal")]


def test_forward_high_and_low():
    up45 = [0, np.sqrt(0.5), np.sqrt(0.5)]
    down45_left = [np.sqrt(0.5), -np.sqrt(0.5), 0]
    c = codes_of(up45, down45_left, "forward", "forward")
    assert state_symbol(c[0]) == ("Forward", "High")
    assert state_symbol(c[1]) == ("Left", "Low")


@pytest.mark.parametrize("phi,expected", [
    (0.0, "Forward"), (22.5, "Forward"), (22.5001, "Left Forward"), (67.5, "Left Forward"), (67.6, "Left"),
    (112.5, "Left"), (112.6, "Left Backward"), (157.5, "Left Backward"), (157.6, "Backward"), (180.0, "Backward"),
    (-157.5, "Backward"), (-157.4, "Right Backward"), (-112.5, "Right Backward"), (-112.4, "Right"),
    (-67.5, "Right"), (-67.4, "Right Forward"), (-22.5, "Right Forward"), (-22.4, "Forward")])
def test_direction_sectors(phi, expected):
    assert state_symbol(quantize(90.0, phi))[0] == expected


@pytest.mark.parametrize("theta,expected", [
    (0.0, ("Place", "High")), (22.49, ("Place", "High")), (22.5, ("Forward", "High")), (67.49, ("Forward", "High")),
    (67.5, ("Forward", "Normal")), (112.49, ("Forward", "Normal")), (112.5, ("Forward", "Low")),
    (157.49, ("Forward", "Low")), (157.5, ("Place", "Low")), (180.0, ("Place", "Low"))])
def test_level_bins(theta, expected):
    assert state_symbol(quantize(theta, 0.0)) == expected


def test_nan_is_unknown_and_zero_limb_is_place_high():
    j = arms(UNIT["forward"], UNIT["forward"], UNIT["down"], UNIT["down"])
    j[3] = j[0].copy()  # left elbow on the shoulder: zero upper arm
    j[6] = np.full((1, 3), np.nan)  # right wrist missing
    c = labanotation(*j)[0]
    assert c[LIMBS.index("right wrist")] == UNKNOWN
    assert c[LIMBS.index("left elbow")] == PLACE_HIGH  # LabanEditor's to_sphere gives theta 0 for r == 0


def test_rotation_invariance_and_first_frame_mode():
    rng = np.random.default_rng(0)
    j = arms(UNIT["forward"], [0, 0.5, 0.87], UNIT["left"], UNIT["down"], n=5)
    j = [x + rng.normal(0, 0.01, x.shape) for x in j]
    base = labanotation(*j)
    a = np.radians(70)
    rot = np.array([[np.cos(a), 0, np.sin(a)], [0, 1, 0], [-np.sin(a), 0, np.cos(a)]])  # about the vertical
    turned = [x @ rot.T for x in j]
    np.testing.assert_array_equal(labanotation(*turned), base)
    # first_frame: a speaker who turns after frame 0 is read in frame 0's body frame
    turning = [np.concatenate([x[:1], x[1:] @ rot.T]) for x in j]
    per = labanotation(*turning)
    first = labanotation(*turning, body_frame_mode="first_frame")
    np.testing.assert_array_equal(per, base)
    assert (first[1:] != base[1:]).any() and (first[0] == base[0]).all()


def test_joint_maps_agree():
    j = arms(UNIT["right"], UNIT["forward"], UNIT["left"], UNIT["up"], n=2)
    kin = np.zeros((2, 25, 3))
    can = np.zeros((2, 13, 3))
    for (name, arr) in zip(("shoulder_l", "shoulder_r", "spine_mid", "elbow_l", "elbow_r", "wrist_l", "wrist_r"), j):
        kin[:, KINECT_JOINTS[name]] = arr
        can[:, CANONICAL_JOINTS[name]] = arr
    np.testing.assert_array_equal(labanotation_from_positions(kin, "kinect_v2"),
                                  labanotation_from_positions(can, "canonical"))


def test_state_codes():
    assert len(STATES) == 27 and len(set(STATES)) == 27
    assert state_code("Forward", "Normal") == FORWARD_NORMAL
    assert state_code("Place", "Low") == PLACE_LOW
    for i, s in enumerate(STATES):
        assert state_code(*s) == i
    for d in DIRECTIONS:
        assert state_symbol(state_code(d, "High")) == (d, "High")
    with pytest.raises(ValueError, match="unknown Labanotation state"):
        state_code("Up", "High")
    with pytest.raises(ValueError):
        state_symbol(-1)


def test_angle_functions_agree_with_fast_path():
    from tgt_dataset.motion.laban import limb_angles, limb_vectors
    rng = np.random.default_rng(3)
    j = [x + rng.normal(0, 0.2, (500, 3)) for x in arms(UNIT["down"], UNIT["down"], UNIT["down"], UNIT["down"], 500)]
    frame = body_frame(*j[:3])
    theta, phi = limb_angles(limb_vectors(j[0], j[1], j[3], j[4], j[5], j[6]), frame)
    np.testing.assert_array_equal(quantize(theta, phi), labanotation(*j))
    assert len(np.unique(labanotation(*j))) > 15  # the random arms visit many states
