"""Consensus gestures from several workers' spans on the same clips.

1. Boundaries: each worker's span starts and ends vote for a boundary; a boundary is kept where at least
   `min_support` of the clip's workers put one within `tolerance_s` of each other (peaks of a summed
   Gaussian vote curve), and placed at the median of those workers' nearest boundaries.
2. Intervals between consecutive boundaries are gesture candidates; each worker votes the type of their span
   covering most of the interval (or abstains). Intervals covered by fewer than `min_coverage` of the
   clip's workers are rest, not gestures.
3. Types: the intervals of all clips are items for one aggregation (majority / Dawid-Skene / one-coin), so
   worker reliabilities are learnt across the whole batch.
4. Representative words of an imagistic gesture: the words picked by at least `min_word_share` of the
   workers who called it imagistic (or the most-picked ones when none reaches that).
Per-word and per-frame labels use each worker's label of each word / frame as observations, combined with
the worker model fitted on the gestures (words inside one gesture are not independent items: fitting EM on
them overcounts the evidence and can lock onto a bad solution).
The result's outputs: the gestures as corpus annotations, the agreement per level and the fitted worker model.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
import pandas as pd
from scipy.signal import find_peaks

from tgt_dataset.records import GESTURE_TYPES, GestureAnnotation

from .aggregate import Aggregation, aggregate, apply_model
from .agreement import agreement_report
from .spans import TYPE_INDEX, UNLABELLED, Span, frame_labels, word_labels

IMAGISTIC = TYPE_INDEX["Imagistic"]


@dataclass(frozen=True)
class ConsensusParams:
    tolerance_s: float = 0.3  # boundaries of different workers closer than this are the same boundary
    min_support: float = 0.5  # share of a clip's workers that must mark a boundary
    min_coverage: float = 0.5  # share of a clip's workers whose spans must cover an interval (and a word/frame)
    min_duration_s: float = 0.2  # shorter consensus intervals are dropped
    min_word_share: float = 0.5  # share of imagistic voters that must pick a representative word
    grid_hz: float = 100.0  # resolution of the boundary vote curve


@dataclass
class ClipAnswers:
    """All kept answers for one clip (times relative to the clip start)."""

    clip: str
    duration: float
    workers: list[str]
    spans: list[list[Span]]  # parallel to workers
    word_times: np.ndarray = field(default_factory=lambda: np.zeros((0, 2)))  # (n_words, 2) start, end
    fps: float = 25.0


@dataclass
class Interval:
    clip: str
    start: float
    end: float
    votes: np.ndarray  # (n_workers of the clip,) type code or -1 (abstained)
    words: list[tuple[int, ...]]  # per worker: representative words of the span they voted with
    start_support: int = 0
    end_support: int = 0

    @property
    def coverage(self) -> float:
        return float((self.votes >= 0).mean()) if len(self.votes) else 0.0


def _needed(share: float, n: int) -> int:
    return max(1, int(math.ceil(share * n - 1e-9)))


def consensus_boundaries(spans: list[list[Span]], duration: float, p: ConsensusParams) -> list[tuple[float, int]]:
    """[(time, support)] of the boundaries enough workers agree on, in time order."""
    per_worker = [np.unique(np.round([t for s in sp for t in (s.start, s.end)], 4)) for sp in spans]
    n_workers = len(spans)
    if not n_workers or not any(len(b) for b in per_worker):
        return []
    tol = p.tolerance_s
    sigma = tol / 2.0
    grid = np.arange(-tol, duration + tol + 1.0 / p.grid_hz, 1.0 / p.grid_hz)
    curve = np.zeros(len(grid))
    for b in per_worker:
        if len(b):  # a worker counts once per location, however many of their boundaries sit there
            curve += np.exp(-0.5 * ((grid[:, None] - b[None, :]) / sigma) ** 2).max(axis=1)
    need = _needed(p.min_support, n_workers)
    peaks, _ = find_peaks(np.pad(curve, 1), distance=max(1, int(tol * p.grid_hz)))
    peaks = peaks - 1
    out: list[tuple[float, int]] = []
    for i in peaks[np.argsort(-curve[peaks], kind="stable")]:
        t = grid[i]
        nearest = [b[np.argmin(np.abs(b - t))] for b in per_worker if len(b) and np.abs(b - t).min() <= tol]
        if len(nearest) < need:
            continue
        at = float(np.median(nearest))
        if all(abs(at - q) > tol / 2 for q, _ in out):
            out.append((min(max(at, 0.0), duration), len(nearest)))
    return sorted(out)


def interval_vote(spans: list[Span], start: float, end: float, min_overlap: float = 0.5) -> tuple[int, tuple[int, ...]]:
    """A worker's vote for [start, end): the type of their span overlapping it most, if that span covers at
    least `min_overlap` of it; else (-1, ())."""
    best, best_ov = None, 0.0
    for s in spans:
        ov = min(end, s.end) - max(start, s.start)
        if ov > best_ov:
            best, best_ov = s, ov
    if best is None or best_ov < min_overlap * (end - start):
        return UNLABELLED, ()
    return TYPE_INDEX[best.type], best.words


def clip_intervals(clip: ClipAnswers, p: ConsensusParams) -> list[Interval]:
    bounds = consensus_boundaries(clip.spans, clip.duration, p)
    need = _needed(p.min_coverage, len(clip.workers))
    out = []
    for (a, sa), (b, sb) in zip(bounds[:-1], bounds[1:]):
        if b - a < p.min_duration_s:
            continue
        votes, words = zip(*(interval_vote(sp, a, b) for sp in clip.spans))
        iv = Interval(clip.clip, a, b, np.array(votes, dtype=np.int64), list(words), sa, sb)
        if (iv.votes >= 0).sum() >= need:
            out.append(iv)
    return out


def representative_words(interval: Interval, word_times: np.ndarray, p: ConsensusParams) -> tuple[int, ...]:
    """Words picked by enough of the workers who voted imagistic, restricted to words near the interval."""
    voters = [w for v, w in zip(interval.votes, interval.words) if v == IMAGISTIC]
    if not voters:
        return ()
    picks = np.array([i for w in voters for i in set(w)], dtype=np.int64)
    if len(word_times):
        near = (word_times[picks, 1] > interval.start - p.tolerance_s) & (word_times[picks, 0] < interval.end + p.tolerance_s) \
            if len(picks) and picks.max() < len(word_times) else np.zeros(len(picks), bool)
        picks = picks[near]
    if not len(picks):
        return ()
    ids, counts = np.unique(picks, return_counts=True)
    chosen = ids[counts >= _needed(p.min_word_share, len(voters))]
    if not len(chosen):
        chosen = ids[counts == counts.max()]
    return tuple(int(i) for i in chosen)


@dataclass
class ConsensusResult:
    gestures: pd.DataFrame  # clip, start, end, type, confidence, agreement, coverage, n_workers, workers, words
    words: pd.DataFrame  # clip, index, label, confidence, n_votes, agreement
    frames: pd.DataFrame  # clip, frame, label, confidence, n_votes
    levels: dict[str, Aggregation]  # "gesture" / "word" / "frame" -> the fitted aggregation
    observations: dict[str, tuple[np.ndarray, np.ndarray, np.ndarray, int]]  # level -> item, worker, label, n_items
    workers: list[str]


def _fit(method, item, worker, label, n_items, n_workers, seed, options) -> Aggregation:
    return aggregate(method, item, worker, label, n_items, n_workers, len(GESTURE_TYPES), seed=seed, **options)


def _label_table(agg: Aggregation, item, label, keep: np.ndarray) -> tuple[list[str], np.ndarray, np.ndarray, np.ndarray]:
    labels = np.where(keep & (agg.labels >= 0), agg.labels, -1)
    names = [GESTURE_TYPES[i] if i >= 0 else "" for i in labels]
    conf = np.where(labels >= 0, agg.posterior.max(axis=1), np.nan)
    same = np.bincount(item, weights=(labels[item] == label).astype(float), minlength=len(labels))
    with np.errstate(invalid="ignore", divide="ignore"):
        agree = np.where(labels >= 0, same / agg.n_observations, np.nan)
    return names, conf, agree, agg.n_observations


def build_consensus(clips: list[ClipAnswers], method: str = "dawid_skene", params: ConsensusParams | None = None,
                    seed: int = 0, frames: bool = True, options: dict | None = None) -> ConsensusResult:
    """Consensus gestures, word labels and frame labels for a batch of clips (see the module docstring)."""
    p = params or ConsensusParams()
    options = options or {}
    all_workers = sorted({w for c in clips for w in c.workers})
    wcode = {w: i for i, w in enumerate(all_workers)}
    n_w = len(all_workers)

    # gestures: intervals as items
    intervals = [iv for c in clips for iv in clip_intervals(c, p)]
    clip_of = {c.clip: c for c in clips}
    gi, gw, gl = [], [], []
    for k, iv in enumerate(intervals):
        c = clip_of[iv.clip]
        for j, v in enumerate(iv.votes):
            if v >= 0:
                gi.append(k), gw.append(wcode[c.workers[j]]), gl.append(v)
    gi, gw, gl = (np.asarray(a, dtype=np.int64) for a in (gi, gw, gl))
    g_agg = _fit(method, gi, gw, gl, len(intervals), n_w, seed, options)
    g_names, g_conf, g_agree, g_n = _label_table(g_agg, gi, gl, np.ones(len(intervals), bool))
    rows = []
    for k, iv in enumerate(intervals):
        c = clip_of[iv.clip]
        words = representative_words(iv, c.word_times, p) if g_names[k] == "Imagistic" else ()
        rows.append({"clip": iv.clip, "start": iv.start, "end": iv.end, "type": g_names[k],
                     "confidence": float(g_conf[k]), "agreement": float(g_agree[k]), "coverage": iv.coverage,
                     "n_workers": int(g_n[k]), "start_support": iv.start_support, "end_support": iv.end_support,
                     "workers": [c.workers[j] for j, v in enumerate(iv.votes) if v >= 0],
                     "words": list(words)})
    gestures = pd.DataFrame(rows, columns=["clip", "start", "end", "type", "confidence", "agreement", "coverage",
                                           "n_workers", "start_support", "end_support", "workers", "words"])

    levels = {"gesture": g_agg}
    observations = {"gesture": (gi, gw, gl, len(intervals))}
    words_df, w_agg, w_obs = _unit_labels(clips, wcode, g_agg, seed, p, unit="word")
    levels["word"], observations["word"] = w_agg, w_obs
    frames_df = pd.DataFrame(columns=["clip", "frame", "label", "confidence", "n_votes"])
    if frames:
        frames_df, f_agg, f_obs = _unit_labels(clips, wcode, g_agg, seed, p, unit="frame")
        levels["frame"], observations["frame"] = f_agg, f_obs
    return ConsensusResult(gestures, words_df, frames_df, levels, observations, all_workers)


def _unit_labels(clips, wcode, fitted: Aggregation, seed, p, unit: str):
    """Per-word or per-frame items: each worker's label for each unit of the clips they answered."""
    items, workers, labels, clip_col, idx_col, need = [], [], [], [], [], []
    offset = 0
    for c in clips:
        n_units = len(c.word_times) if unit == "word" else int(round(c.duration * c.fps))
        if n_units == 0:
            continue
        for w, sp in zip(c.workers, c.spans):
            lab = (word_labels(sp, c.word_times[:, 0], c.word_times[:, 1]) if unit == "word"
                   else frame_labels(sp, n_units, c.fps))
            ok = np.flatnonzero(lab >= 0)
            items.append(ok + offset), workers.append(np.full(len(ok), wcode[w])), labels.append(lab[ok])
        clip_col += [c.clip] * n_units
        idx_col.append(np.arange(n_units))
        need.append(np.full(n_units, _needed(p.min_coverage, len(c.workers))))
        offset += n_units
    cat = (lambda xs: np.concatenate(xs).astype(np.int64) if xs else np.zeros(0, np.int64))
    it, wk, lb = cat(items), cat(workers), cat(labels)
    agg = apply_model(fitted, it, wk, lb, offset, seed=seed)
    keep = agg.n_observations >= cat(need) if offset else np.zeros(0, bool)
    names, conf, agree, n = _label_table(agg, it, lb, keep)
    df = pd.DataFrame({"clip": clip_col, ("index" if unit == "word" else "frame"): cat(idx_col), "label": names,
                       "confidence": conf, "n_votes": n.astype(np.int64)})
    if unit == "word":
        df["agreement"] = agree
    return df, agg, (it, wk, lb, offset)


def consensus_annotations(gestures: pd.DataFrame, corpus, method: str) -> list[GestureAnnotation]:
    """The consensus gestures as corpus annotations: clip times back to video times (inside the segment), word
    indices to the words' text, ids `<clip>_c<k>` in time order, source `crowd:<method>`."""
    out = []
    for clip, g in gestures.groupby("clip", sort=True):
        seg = corpus.segment(clip)
        for k, r in enumerate(g.sort_values("start").itertuples(index=False)):
            words = tuple(seg.words[i].text for i in r.words if 0 <= i < len(seg.words))
            start = min(seg.end, seg.start + float(r.start))
            out.append(GestureAnnotation(segment=clip, start=start, end=max(start, min(seg.end, seg.start + float(r.end))),
                                         type=r.type, words=words, agreement=float(r.agreement),
                                         workers=tuple(r.workers), id=f"{clip}_c{k:03d}", source=f"crowd:{method}"))
    return out


def consensus_agreement(result: ConsensusResult) -> dict:
    """Per level (gesture / word / frame): the workers' agreement with each other and with the consensus."""
    agreement = {}
    for level, (item, worker, label, n_items) in result.observations.items():
        agreement[level] = agreement_report(item, worker, label, result.levels[level].labels, n_items,
                                            len(result.workers), GESTURE_TYPES, result.workers)
    return agreement


def workers_estimated(result: ConsensusResult, method: str) -> dict:
    """The worker model fitted on the consensus gestures (words and frames are labelled with it), with each
    worker's number of judgements per level."""
    agg = result.levels["gesture"]
    n = {level: np.bincount(obs[1], minlength=len(result.workers)) for level, obs in result.observations.items()}
    return {"method": method, "labels": GESTURE_TYPES, "fitted_on": "gesture",
            "class_prior": agg.class_prior.round(6).tolist(), "iterations": agg.n_iter, "converged": agg.converged,
            "workers": {w: {"n": {level: int(c[j]) for level, c in n.items()},
                            "accuracy": round(float(agg.worker_accuracy[j]), 6),
                            "confusion": agg.confusion[j].round(6).tolist()}
                        for j, w in enumerate(result.workers)}}
