import numpy as np
import pytest

from library_build.generate import (fit_length, median_bone_lengths, merge_short_runs, rest_pose, retarget,
                                    span_frames, word_runs)
from library_build.robot import choose_tag, read_tags, tag_scores
from tgt_dataset.records import WordTiming
from tgt_dataset.skeletons import CANONICAL


def words(n, step=0.4):
    return [WordTiming(f"w{i}", i * step + 0.1, i * step + 0.35) for i in range(n)]


def test_word_runs_and_spans_tile_the_utterance():
    types = ["Beat", "Beat", "Imagistic", "No-Gesture", "No-Gesture", "Beat"]
    runs = word_runs(types)
    assert runs == [(0, 2, "Beat"), (2, 3, "Imagistic"), (3, 5, "No-Gesture"), (5, 6, "Beat")]
    spans = span_frames(words(6), runs, duration=2.6, fps=25)
    assert spans[0][0] == 0 and spans[-1][1] == 65
    assert all(a[1] == b[0] for a, b in zip(spans, spans[1:]))  # contiguous
    assert spans[1][0] == round(words(6)[2].start * 25)


def test_short_runs_join_a_neighbour():
    types = ["Beat"] * 4 + ["Imagistic"] + ["Beat"] * 4
    runs = merge_short_runs(word_runs(types), words(9, step=0.3), 2.8, 25, min_frames=10)
    spans = span_frames(words(9, step=0.3), runs, 2.8, 25)
    assert all(b - a >= 10 for a, b in spans)
    assert len(runs) < 3


def test_retarget_keeps_directions_and_sets_lengths():
    rng = np.random.default_rng(0)
    m = rng.normal(size=(5, 13, 3))
    lengths = np.full(13, 0.3)
    out = retarget(m, lengths)
    for c, p in enumerate(CANONICAL.parents):
        if p < 0:
            continue
        d_in = (m[:, c] - m[:, p]) / np.linalg.norm(m[:, c] - m[:, p], axis=-1, keepdims=True)
        d_out = out[:, c] - out[:, p]
        np.testing.assert_allclose(np.linalg.norm(d_out, axis=-1), 0.3, atol=1e-9)
        np.testing.assert_allclose(d_out / 0.3, d_in, atol=1e-9)
    np.testing.assert_allclose(median_bone_lengths([out])[1:], 0.3)


def test_rest_pose_hangs_the_arms():
    pose = rest_pose(np.full(13, 0.25))
    assert pose[CANONICAL.index("l_wrist"), 1] < pose[CANONICAL.index("l_elbow"), 1] < pose[CANONICAL.index("l_shoulder"), 1]


def test_fit_length_caps_the_stretch():
    m = np.linspace(0, 1, 10)[:, None, None] * np.ones((10, 13, 3))
    out = fit_length(m, 40, max_stretch=1.5)
    assert out.shape[0] == 40
    np.testing.assert_allclose(out[15:], np.broadcast_to(out[14], out[15:].shape))  # holds after 15 frames
    assert fit_length(m, 12, 1.5).shape[0] == 12


def test_robot_tag_scoring_rule():
    # 2 input words, 3 trigger words owned by tags 0, 0, 1
    sim = np.array([[0.9, 0.1, 0.3], [0.55, 0.2, 0.7]])
    scores = tag_scores(sim, np.array([0, 0, 1]), 3)
    np.testing.assert_allclose(scores, [1.0 + 0.5, 0.0 + 1.0, 0.0])
    rng = np.random.default_rng(0)
    assert choose_tag(scores, rng, beat_index=2) == 0  # only tag 0 is above 0.95 x max
    assert choose_tag(np.zeros(3), rng, beat_index=2) == 2  # nothing triggers: beat


def test_robot_library_tags(realdata):
    tags = read_tags(realdata / "robot_library" / "tag_lab_word.txt")
    assert len(tags) == 46 and tags[0].name == "beat"
    files = {p.stem for p in (realdata / "robot_library" / "labanotation_library").glob("*.json")}
    assert all(g in files for t in tags for g in t.gestures)
