"""Consensus boundaries, intervals, representative words; boundary error on a simulated crowd."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from annotation.consensus import (ClipAnswers, ConsensusParams, build_consensus, clip_intervals,
                                  consensus_boundaries, representative_words)
from annotation.evaluate import boundary_errors, boundary_summary, label_accuracy
from annotation.simulate import random_confusions, true_gestures, worker_spans
from annotation.spans import Span

P = ConsensusParams()


def test_boundaries_need_support_and_take_the_median():
    w = [[Span(1.0, 2.0, "Beat"), Span(2.0, 3.0, "Imagistic")],
         [Span(1.1, 2.1, "Beat"), Span(2.1, 3.1, "Imagistic")],
         [Span(0.9, 1.9, "Beat"), Span(1.9, 2.9, "Imagistic"), Span(4.0, 4.5, "Beat")]]
    b = consensus_boundaries(w, 6.0, P)
    assert [round(t, 3) for t, _ in b] == [1.0, 2.0, 3.0]  # 4.0 / 4.5 have one worker only
    assert [s for _, s in b] == [3, 3, 3]
    # at the clip edges too
    edge = consensus_boundaries([[Span(0.0, 1.0, "Beat")]] * 2, 1.0, P)
    assert [t for t, _ in edge] == [0.0, 1.0]


def test_intervals_votes_and_rest():
    w = [[Span(1.0, 2.0, "Beat"), Span(3.0, 4.0, "Imagistic", (5,))],
         [Span(1.05, 2.0, "Beat"), Span(3.0, 4.1, "Imagistic", (5, 6))],
         [Span(1.0, 1.95, "No-Gesture"), Span(3.05, 4.0, "Beat")]]
    clip = ClipAnswers("c", 5.0, ["a", "b", "c"], w, np.array([[k * 0.5, k * 0.5 + 0.4] for k in range(10)]))
    iv = clip_intervals(clip, P)
    assert len(iv) == 2  # the 2.0-3.0 gap is rest: nobody covers it
    assert iv[0].votes.tolist() == [0, 0, 2] and iv[1].votes.tolist() == [1, 1, 0]
    assert representative_words(iv[1], clip.word_times, P) == (5, 6)  # both pick 5; 6 by one of two = 50%
    strict = ConsensusParams(min_word_share=0.75)
    assert representative_words(iv[1], clip.word_times, strict) == (5,)


def test_build_consensus_outputs():
    w = [[Span(0.0, 1.0, "Beat"), Span(1.0, 2.0, "Imagistic", (2,))],
         [Span(0.0, 1.0, "Beat"), Span(1.0, 2.0, "Imagistic", (2,))],
         [Span(0.0, 1.0, "Beat"), Span(1.0, 2.0, "No-Gesture")]]
    wt = np.array([[0.1, 0.3], [0.5, 0.8], [1.2, 1.6], [1.7, 1.9]])
    res = build_consensus([ClipAnswers("c", 2.0, ["a", "b", "c"], w, wt, 25.0)], "dawid_skene")
    g = res.gestures
    assert g["type"].tolist() == ["Beat", "Imagistic"] and g["words"].tolist() == [[], [2]]
    assert g["agreement"].tolist() == pytest.approx([1.0, 2 / 3])
    assert res.words["label"].tolist() == ["Beat", "Beat", "Imagistic", "Imagistic"]
    assert len(res.frames) == 50 and (res.frames["label"] != "").all()
    assert set(res.levels) == {"gesture", "word", "frame"}


def simulated_batch(n_clips, n_workers, spammers, seed, jitter=0.12):
    rng = np.random.default_rng(seed)
    conf = random_confusions(n_workers, 3, rng, accuracy=(0.6, 0.95), spammers=spammers)
    clips, truth = [], []
    for c in range(n_clips):
        d = float(rng.uniform(6, 12))
        tg = true_gestures(d, rng)
        ws = rng.choice(n_workers, int(rng.integers(3, 6)), replace=False)
        clips.append(ClipAnswers(f"c{c}", d, [f"w{j}" for j in ws],
                                 [worker_spans(tg, conf[j], rng, jitter, duration=d) for j in ws]))
        truth += [{"clip": f"c{c}", "start": g.start, "end": g.end, "type": g.type} for g in tg]
    return clips, pd.DataFrame(truth), conf


@pytest.mark.parametrize("spammers", [0.0, 0.25])
def test_simulated_crowd_boundaries_and_types(spammers):
    clips, truth, conf = simulated_batch(150, 25, spammers, seed=5)
    acc = {}
    for m in ("majority", "dawid_skene", "one_coin"):
        res = build_consensus(clips, m, frames=False)
        err = boundary_errors(res.gestures, truth)
        s = boundary_summary(err)
        acc[m] = label_accuracy(np.where(err["type_ok"], truth["type"], "x"), truth["type"])["accuracy"]
        # per-worker jitter 120 ms; the median of 3-5 workers is much closer
        assert s["matched"] > 0.95 and s["median_ms"] < 80 and s["mean_ms"] < 120
    assert acc["dawid_skene"] >= acc["majority"]
    if spammers:
        assert acc["dawid_skene"] >= acc["majority"] + 0.02
