import numpy as np
import pytest

from library_build.clips import GestureClip
from library_build.no_gesture import NoGestureLibrary, build_no_gesture_library, end_labans
from library_build.store import MotionStore
from tgt_dataset.errors import TgtError
from tgt_dataset.motion.laban import STATES, labanotation_from_positions
from tgt_dataset.testing.poses import NO_GESTURE_POSES, interpolate_keys, pose_arms


def hold(a, b, n):
    keys = np.stack([NO_GESTURE_POSES[a], NO_GESTURE_POSES[b]])
    return pose_arms(interpolate_keys(keys, np.array([0.0, n - 1.0]), n))


def make(spec):
    clips = [GestureClip(id=f"n{i}", segment="s", type="No-Gesture", start=0, end=n / 25, motion=hold(a, b, n),
                         fps=25.0) for i, (a, b, n) in enumerate(spec)]
    built = build_no_gesture_library(clips)
    lib = NoGestureLibrary(built.entries, MotionStore(built.arrays["positions"], built.arrays["offsets"]),
                           built.arrays["laban_first"], built.arrays["laban_last"], 25.0)
    return lib, built


def test_end_labanotation_is_that_of_the_first_and_last_frames():
    m = hold(0, 1, 40)
    first, last = end_labans(m)
    codes = labanotation_from_positions(m, "canonical")
    assert np.array_equal(first, codes[0]) and np.array_equal(last, codes[-1])
    assert STATES[first[1]] == ("Place", "Low")  # right wrist hanging
    assert not np.array_equal(first, last)


def test_query_matches_both_neighbours_then_length():
    lib, built = make([(0, 0, 40), (0, 1, 30), (0, 1, 60), (1, 2, 40), (2, 0, 40)])
    prev = end_labans(hold(2, 0, 20))[1]  # the previous gesture ends hanging
    nxt = end_labans(hold(1, 1, 20))[0]  # the next one starts with the hands together
    r = lib.query(prev, nxt, n_frames=55)
    assert r.entry_id == "n2"  # 0 -> 1, and 60 frames stretches least to 55
    assert r.detail["cost"] == pytest.approx(0.0)
    assert r.n_frames == 55
    first, last = end_labans(r.motion)
    assert np.array_equal(first, prev) and np.array_equal(last, nxt)  # the ends match the neighbours
    assert np.array_equal(r.motion[0], lib.store[r.entry][0]) and np.array_equal(r.motion[-1], lib.store[r.entry][-1])


def test_query_with_one_neighbour_and_scores():
    lib, _ = make([(0, 0, 40), (1, 2, 40), (2, 2, 40)])
    together = end_labans(hold(1, 1, 10))[0]
    r = lib.query(prev_laban=together, next_laban=None, n_frames=None)
    assert r.entry_id == "n1" and r.n_frames == 40
    score = np.stack([end_labans(hold(0, 0, 10))[0], together])  # (K, 4): its last row counts
    assert lib.query(prev_laban=score).entry_id == "n1"
    with pytest.raises(TgtError, match="4 limb states"):
        lib.query(prev_laban=[1, 2, 3])


def test_costs_are_the_wrist_labanotation_distance():
    from tgt_dataset.motion.distance import laban_distance
    lib, _ = make([(0, 1, 30), (1, 2, 30), (2, 0, 30)])
    prev, nxt = lib.laban_last[0], lib.laban_first[2]
    c = lib.costs(prev, nxt)
    for i in range(3):
        want = laban_distance(prev[None], lib.laban_first[i][None]) + laban_distance(lib.laban_last[i][None], nxt[None])
        assert c[i] == pytest.approx(want)
