import numpy as np
import pandas as pd
import pytest

from library_build.beat import BeatLibrary, beat_keyframes, build_beat_library, limit_speedup, match_keyframes
from library_build.clips import GestureClip
from library_build.store import MotionStore, pack_motions
from tgt_dataset.errors import TgtError
from tgt_dataset.testing.poses import REST, REST_ANGLES, pose_arms


def stroke_motion(n, turns):
    """Right wrist swinging up and down, mid-swing at both ends, turning at frames (i + 0.5) / turns * (n - 1)."""
    ang = np.repeat(REST_ANGLES[None], n, axis=0).copy()
    u = np.arange(n) / (n - 1)
    ang[:, 1, 0] = 120 - 30 * np.sin(np.pi * turns * u)
    return pose_arms(ang)


def test_keyframes_sit_where_the_hand_turns():
    m = stroke_motion(121, turns=3)
    kf = beat_keyframes(m, 25.0)
    assert kf.tolist() == [21, 61, 101]  # turns at 20, 60, 100 (the smoothing shifts them by a frame)
    assert beat_keyframes(m[:2], 25.0).size == 0
    # with the motion around it, a clip's keyframes are those of the whole motion that fall inside it
    inner = beat_keyframes(m[40:90], 25.0, before=m[25:40], after=m[90:105])
    assert inner.tolist() == [21]  # frame 61 of the whole


def test_match_keyframes_keeps_order_and_nearest_relative_times():
    src, dst = match_keyframes(np.array([10, 50, 90]), 100, np.array([5, 45]), 50)
    assert src.tolist() == [10, 90] and dst.tolist() == [5, 45]
    src, dst = match_keyframes(np.array([20]), 40, np.array([3, 20, 37]), 40)
    assert src.tolist() == [20] and dst.tolist() == [20]
    src, dst = match_keyframes(np.array([1, 2]), 4, np.array([1, 2]), 4)
    assert src.tolist() == [1, 2]


def make_library(spec):
    """spec: list of (n_frames, turns) -> a BeatLibrary built through build_beat_library."""
    clips = [GestureClip(id=f"b{i}", segment="s", type="Beat", start=0, end=n / 25, motion=stroke_motion(n, t),
                         fps=25.0) for i, (n, t) in enumerate(spec)]
    built = build_beat_library(clips)
    return BeatLibrary(built.entries, MotionStore(built.arrays["positions"], built.arrays["offsets"]), 25.0), built


def test_query_same_count_closest_length_and_exact_landing():
    lib, built = make_library([(60, 2), (100, 2), (80, 3), (150, 3), (60, 1)])
    counts = dict(zip(built.entries["id"], built.entries["n_keyframes"]))
    assert list(built.entries["n_keyframes"]) == sorted(built.entries["n_keyframes"])  # the table is the index
    audio = [10, 31, 52]
    r = lib.query(audio, n_frames=70)
    assert counts[r.entry_id] == 3 and r.source_frames == 80  # same count, closest length
    assert r.motion.shape == (70, 13, 3) and r.detail["exact_count"]
    src = lib.keyframes[r.entry]
    assert np.array_equal(r.keyframes, audio)
    assert np.array_equal(r.motion[audio], lib.motion(r.entry)[src])  # bit for bit
    assert np.array_equal(r.motion[0], lib.motion(r.entry)[0])


def test_query_falls_back_to_the_nearest_count():
    lib, built = make_library([(60, 1), (90, 3)])
    r = lib.query([8, 20, 33, 45, 60, 70], n_frames=80)  # six audio keyframes, none in the library
    assert r.detail["n_keyframes"] == 3 and not r.detail["exact_count"]
    assert len(r.keyframes) == 3 and set(r.keyframes) <= {8, 20, 33, 45, 60, 70}
    src = r.detail["source_keyframes"]
    assert np.array_equal(r.motion[r.keyframes], lib.motion(r.entry)[src])
    r0 = lib.query([], n_frames=50)
    assert r0.n_frames == 50 and r0.keyframes.size == 0


def test_query_rejects_bad_keyframes():
    lib, _ = make_library([(60, 2)])
    with pytest.raises(TgtError, match="increase"):
        lib.query([20, 10], n_frames=40)
    with pytest.raises(TgtError, match="increase"):
        lib.query([10, 40], n_frames=40)


def test_keyframe_range_rejects():
    clips = [GestureClip(id="many", segment="s", type="Beat", start=0, end=4, motion=stroke_motion(200, 12),
                         fps=25.0),
             GestureClip(id="still", segment="s", type="Beat", start=0, end=1,
                         motion=np.repeat(REST[None], 30, 0).astype(np.float32), fps=25.0)]
    from library_build.beat import BeatParams
    built = build_beat_library(clips, BeatParams(min_keyframes=1, max_keyframes=8))
    assert len(built.entries) == 0
    assert set(built.rejects["reason"]) == {"keyframes_out_of_range"}
    assert built.stats["rejects"] == {"gesture:keyframes_out_of_range": 2}


def test_unsorted_table_is_indexed_on_load():
    _, built = make_library([(60, 2), (90, 3), (70, 1)])
    order = [2, 0, 1]
    entries = built.entries.iloc[order].reset_index(drop=True)
    store = MotionStore(**pack_motions([MotionStore(built.arrays["positions"], built.arrays["offsets"])[i]
                                        for i in order]))
    lib = BeatLibrary(entries, store, 25.0)
    for i in range(len(lib)):
        assert lib.motion(i).shape[0] == lib.lengths[i]
    assert list(lib.counts) == sorted(lib.counts)
    assert isinstance(lib.entries, pd.DataFrame)


def test_limit_speedup_drops_keyframes_a_beat_cannot_reach_in_time():
    # motion keyframes 10, 20, 30 of a 40-frame beat; audio keyframes 12, 14, 30 of a 40-frame span: the piece
    # 10 -> 20 would play in 2 frames (5x faster) and is not used; 10 and 30 still land exactly
    src, dst = limit_speedup(np.array([10, 20, 30]), 40, np.array([12, 14, 30]), 40, max_speedup=2.0)
    assert src.tolist() == [10, 30] and dst.tolist() == [12, 30]
    s0 = np.concatenate([[0], src, [39]])
    d0 = np.concatenate([[0], dst, [39]])
    assert (np.diff(s0) <= 2.0 * np.diff(d0)).all()
    # a last piece squeezed too hard drops pairs from the right; 0 leaves the authors' pairing alone
    src, dst = limit_speedup(np.array([5, 20]), 40, np.array([5, 35]), 40, max_speedup=2.0)
    assert src.tolist() == [5] and dst.tolist() == [5]
    same = limit_speedup(np.array([10, 20, 30]), 40, np.array([12, 14, 30]), 40, max_speedup=0.0)
    assert [a.tolist() for a in same] == [[10, 20, 30], [12, 14, 30]]
