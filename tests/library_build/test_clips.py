import numpy as np
import pandas as pd

from library_build.clips import GestureClip, Limits, locate_words, missing_fraction, screen, select_source
from tgt_dataset.timeseries import fill_gaps


def clip(n, missing_rows=(), id="g"):
    m = np.zeros((n, 13, 3), np.float32) + np.arange(n, dtype=np.float32)[:, None, None]
    raw = m.copy()
    raw[list(missing_rows), 7] = np.nan
    return GestureClip(id=id, segment="s", type="Beat", start=0.0, end=n / 25, motion=fill_gaps(raw)[0], fps=25.0,
                       missing_fraction=missing_fraction(raw))


def test_locate_words_prefers_the_occurrence_during_the_gesture():
    sentence = ("the", "Ball,", "went", "to", "the", "ball")
    times = np.array([[0, 1], [1, 2], [2, 3], [3, 4], [4, 5], [5, 6]], float)
    assert locate_words(("ball",), sentence, times, (5.0, 6.0)) == (5,)
    assert locate_words(("ball",), sentence, times, (0.5, 1.5)) == (1,)
    assert locate_words(("the", "the"), sentence) == (0, 4)  # each occurrence used once
    assert locate_words(("cat",), sentence) == (-1,)


def test_screen_gives_each_reject_its_reason():
    clips = [clip(30, id="ok"), clip(5, id="short"), clip(400, id="long"), clip(30, range(0, 30, 2), id="holes")]
    kept, rejects = screen(clips, Limits(min_frames=10, max_frames=250, max_missing_fraction=0.2))
    assert [c.id for c in kept] == ["ok"]
    assert {r["id"]: r["reason"] for r in rejects} == {"short": "too_short", "long": "too_long",
                                                      "holes": "missing_joints"}
    assert all(r["detail"] for r in rejects)


def test_select_source_prefers_the_crowd_consensus():
    g = pd.DataFrame({"source": ["ground_truth", "crowd:dawid_skene", "crowd:dawid_skene"], "id": ["a", "b", "c"]})
    assert select_source(g, "auto")["id"].tolist() == ["b", "c"]
    assert select_source(g, "all")["id"].tolist() == ["a", "b", "c"]
    assert select_source(g, "crowd")["id"].tolist() == ["b", "c"]
    assert select_source(g, "ground_truth")["id"].tolist() == ["a"]
    assert select_source(g[g.source == "ground_truth"], "auto")["id"].tolist() == ["a"]
