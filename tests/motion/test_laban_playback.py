"""Playback: score -> canonical arm motion -> Labanotation gives the same symbols back."""

from pathlib import Path

import numpy as np
import pytest

from tgt_dataset.motion.laban import CANONICAL_JOINTS, PLACE_LOW, PLACE_NORMAL, labanotation_from_positions
from tgt_dataset.motion.playback import REST_POSE, interpolate_angles, play_score, state_angles
from tgt_dataset.motion.scores import Score, read_score

LIB = Path(__file__).resolve().parents[2].parent / "shared" / "realdata" / "robot_library" / "labanotation_library"


def replayed_codes(score):
    _, pos = play_score(score, times_ms=score.times_ms)
    return labanotation_from_positions(pos, "canonical")


def test_every_state_round_trips():
    codes = np.arange(26)
    limbs = np.stack([codes, codes[::-1], np.roll(codes, 3), np.roll(codes, 7)], axis=1)
    s = Score.from_states("all", 100.0 * np.arange(26), limbs)
    np.testing.assert_array_equal(replayed_codes(s), limbs)


def test_place_normal_plays_as_place_low():
    s = Score.from_states("p", [0, 100], [[PLACE_NORMAL] * 4, [0] * 4])
    assert (replayed_codes(s)[0] == PLACE_LOW).all()


@pytest.mark.skipif(not LIB.is_dir(), reason=f"robot library not found at {LIB}")
def test_robot_library_round_trip():
    for f in sorted(LIB.glob("*.json")):
        s = read_score(f)
        expected = np.where(s.limbs == PLACE_NORMAL, PLACE_LOW, s.limbs)
        got = replayed_codes(s)
        # keyframes sharing a time (hand-made files) play the last of them
        last_at_time = np.r_[s.times_ms[1:] != s.times_ms[:-1], True]
        np.testing.assert_array_equal(got[last_at_time], expected[last_at_time], err_msg=f.name)


def test_rest_pose_and_bone_lengths():
    s = Score.from_states("rest", [0, 1000], [[PLACE_LOW] * 4] * 2)
    times, pos = play_score(s, fps=30)
    assert times[0] == 0 and times[-1] == 1000 and pos.shape == (len(times), 13, 3)
    np.testing.assert_allclose(pos[:, [0, 1, 2, 3, 4, 5, 8, 11, 12]], np.broadcast_to(
        REST_POSE[[0, 1, 2, 3, 4, 5, 8, 11, 12]], (len(times), 9, 3)), atol=1e-6)
    upper = np.linalg.norm(pos[:, CANONICAL_JOINTS["elbow_l"]] - pos[:, CANONICAL_JOINTS["shoulder_l"]], axis=-1)
    np.testing.assert_allclose(upper, 0.28, atol=1e-6)
    assert (pos[:, CANONICAL_JOINTS["wrist_r"], 1] < pos[:, CANONICAL_JOINTS["elbow_r"], 1]).all()  # hanging


def test_forward_arm_points_to_plus_z():
    from tgt_dataset.motion.laban import state_code
    fwd = state_code("Forward", "Normal")
    _, pos = play_score(Score.from_states("f", [0], [[fwd] * 4]), times_ms=[0])
    d = pos[0, CANONICAL_JOINTS["wrist_r"]] - pos[0, CANONICAL_JOINTS["shoulder_r"]]
    np.testing.assert_allclose(d / np.linalg.norm(d), [0, 0, 1], atol=1e-6)


def test_interpolation_short_way_and_place_azimuth():
    from tgt_dataset.motion.laban import state_code
    rb, b = state_code("Right Backward", "Normal"), state_code("Backward", "Normal")
    theta, phi = interpolate_angles([0, 100], [[rb], [b]], [50])
    assert phi[0, 0] == pytest.approx(-157.5)  # via 180, not via 0
    lf_high = state_code("Left Forward", "High")
    theta, phi = interpolate_angles([0, 100], [[PLACE_LOW], [lf_high]], [0, 50, 100])
    assert phi[:, 0].tolist() == [45.0, 45.0, 45.0]  # the lowered arm keeps its azimuth
    assert theta[:, 0].tolist() == [175.0, 110.0, 45.0]
    th, ph = state_angles([-1])
    assert np.isnan(th[0]) and np.isnan(ph[0])
