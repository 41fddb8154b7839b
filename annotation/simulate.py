"""A small simulated crowd for tests and benchmarks: workers with known confusion matrices label items and
mark spans with known boundary jitter. (The full synthetic corpus with its crowd is `tgt synth`; this module
only makes label and span data at any scale, with known answers, without a corpus.)"""

from __future__ import annotations

import numpy as np

from tgt_dataset.records import GESTURE_TYPES

from .spans import Span


def random_confusions(n_workers: int, n_classes: int, rng: np.random.Generator,
                      accuracy=(0.6, 0.95), spammers: float = 0.0) -> np.ndarray:
    """(W, K, K) row-stochastic confusion matrices. Honest workers have per-class accuracy drawn from
    `accuracy`, errors spread unevenly (Dirichlet); a `spammers` fraction answer uniformly at random."""
    conf = np.empty((n_workers, n_classes, n_classes))
    for j in range(n_workers):
        for k in range(n_classes):
            a = rng.uniform(*accuracy)
            err = rng.dirichlet(np.ones(n_classes - 1))
            conf[j, k] = np.insert(err * (1.0 - a), k, a)
    n_spam = int(round(spammers * n_workers))
    if n_spam:
        conf[rng.choice(n_workers, n_spam, replace=False)] = 1.0 / n_classes
    return conf


def simulate_labels(truth: np.ndarray, confusion: np.ndarray, workers_per_item, rng: np.random.Generator,
                    activity: np.ndarray | None = None):
    """Each item gets `workers_per_item` distinct workers (an int or a (lo, hi) range), chosen with
    probability proportional to `activity` (default uniform; skewed activity makes sparse workers).
    Returns (item, worker, label) arrays."""
    truth = np.asarray(truth, dtype=np.int64)
    n_workers, k = confusion.shape[0], confusion.shape[1]
    p = np.ones(n_workers) if activity is None else np.asarray(activity, dtype=float)
    p = p / p.sum()
    lo, hi = (workers_per_item, workers_per_item) if np.isscalar(workers_per_item) else workers_per_item
    counts = rng.integers(lo, hi + 1, size=len(truth))
    items, workers = [], []
    for i, c in enumerate(counts):
        workers.append(rng.choice(n_workers, size=min(c, n_workers), replace=False, p=p))
        items.append(np.full(len(workers[-1]), i))
    item = np.concatenate(items) if items else np.zeros(0, np.int64)
    worker = np.concatenate(workers) if workers else np.zeros(0, np.int64)
    # Sample each label from its worker's row for the true class (inverse CDF, vectorised).
    cdf = np.cumsum(confusion[worker, truth[item]], axis=1)
    label = (rng.random(len(item))[:, None] > cdf).sum(axis=1).clip(0, k - 1)
    return item.astype(np.int64), worker.astype(np.int64), label.astype(np.int64)


def true_gestures(duration: float, rng: np.random.Generator, mean_len: float = 1.5,
                  gap=(0.0, 0.8)) -> list[Span]:
    """Back-to-back gestures with short rests filling a clip, types drawn with the TED proportions."""
    spans, t = [], float(rng.uniform(*gap))
    p = np.array([0.48, 0.30, 0.22])
    while True:
        length = float(np.clip(rng.gamma(4.0, mean_len / 4.0), 0.4, 6.0))
        if t + length > duration:
            break
        spans.append(Span(t, t + length, GESTURE_TYPES[rng.choice(3, p=p)]))
        t += length + (float(rng.uniform(*gap)) if rng.random() < 0.5 else 0.0)
    return spans


def worker_spans(truth: list[Span], confusion: np.ndarray, rng: np.random.Generator, jitter_s: float = 0.1,
                 miss: float = 0.05, duration: float | None = None, word_times=None) -> list[Span]:
    """One worker's answer for a clip: each true gesture marked (or missed with probability `miss`), its
    boundaries moved by Gaussian jitter, its type drawn from the worker's confusion row; imagistic spans
    get the words whose centres fall inside the span (word_times: (n, 2) clip-relative)."""
    out = []
    for g in truth:
        if rng.random() < miss:
            continue
        k = GESTURE_TYPES.index(g.type)
        said = GESTURE_TYPES[int(rng.choice(len(GESTURE_TYPES), p=confusion[k]))]
        s = g.start + rng.normal(0, jitter_s)
        e = g.end + rng.normal(0, jitter_s)
        if duration is not None:
            s, e = max(0.0, s), min(duration, e)
        if e <= s:
            continue
        words = ()
        if said == "Imagistic" and word_times is not None and len(word_times):
            mid = np.asarray(word_times).mean(axis=1)
            inside = np.flatnonzero((mid >= g.start) & (mid < g.end))
            if len(inside):
                words = tuple(int(i) for i in rng.choice(inside, size=min(len(inside), 2), replace=False))
        out.append(Span(s, e, said, tuple(sorted(words))))
    # Neighbouring jittered spans may overlap: cut at the midpoint so one worker never labels twice.
    out.sort(key=lambda sp: sp.start)
    for i in range(1, len(out)):
        a, b = out[i - 1], out[i]
        if b.start < a.end:
            m = 0.5 * (b.start + a.end)
            out[i - 1] = Span(a.start, max(a.start, m), a.type, a.words)
            out[i] = Span(min(b.end, m), b.end, b.type, b.words)
    return [sp for sp in out if sp.end > sp.start]
