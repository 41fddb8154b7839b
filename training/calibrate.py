"""Prior calibration of the gesture-type classifier: a per-class bias on the word logits, fitted on validation
texts so that the shares of the types it predicts (after its window) match a target prior: the TED Gesture-Type
dataset's (`paper`, the default) or the validation labels' own (`validation`).

Why: the head is trained with balanced class weights (macro-F1 is the target), which inflates the rarer
classes' probabilities; on the demo's held-out talks that made 416 of 1,154 words No-Gesture where the truth had
207 (issue 28), and on real aligner transcripts 45 % (BEAT2 takes; docs/training.md, "Real speech"). The bias is
the smallest change that restores the label prior of the training distribution: it is fitted on validation data
only, keeps the order of each word's classes but moves the decision boundaries, and is stored in the model folder
(`config.type_bias`), so every reader of the folder applies it. Pure numpy."""

from __future__ import annotations

import numpy as np

from tgt_dataset.text.word_probs import smooth_probs, softmax

from .data import IGNORE


def predicted_shares(logits: list[np.ndarray], bias: np.ndarray, window: int, n_classes: int,
                     keep: list[np.ndarray] | None = None) -> np.ndarray:
    """Share of each class among the argmax types of the (kept) words, logits + bias -> softmax -> window."""
    counts = np.zeros(n_classes)
    for i, l in enumerate(logits):
        if not len(l):
            continue
        pred = smooth_probs(softmax(l + bias), window).argmax(-1)
        if keep is not None:
            pred = pred[keep[i]]
        counts += np.bincount(pred, minlength=n_classes)
    return counts / max(counts.sum(), 1.0)


def label_shares(targets: list[np.ndarray], n_classes: int) -> np.ndarray:
    y = np.concatenate([np.asarray(t, int) for t in targets]) if targets else np.zeros(0, int)
    y = y[y != IGNORE]
    return np.bincount(y, minlength=n_classes) / max(len(y), 1)


# The TED Gesture-Type dataset's type proportions by count (the paper, section 3; ../shared/docs/algorithms.md):
# Beat, Imagistic, No-Gesture. `calibration=paper` calibrates to these instead of the validation labels' shares.
PAPER_SHARES = (0.48, 0.30, 0.22)
METHODS = ("paper", "validation", "none")


def fit_prior_bias(logits: list[np.ndarray], targets: list[np.ndarray], window: int, *, shares=None,
                   iters: int = 300, step: float = 0.5, floor: float = 0.01) -> np.ndarray:
    """The bias (one value a class, mean 0) whose predicted shares on these words match `shares` (None: their
    label shares).

    Fixed-point iteration in log space: each class's bias moves by step * log(target / predicted) (shares
    floored at `floor` so an empty class does not diverge); the step halves whenever the mismatch grows, and
    the best bias seen (smallest total absolute share difference) is returned. Deterministic."""
    n = int(logits[0].shape[1]) if logits else 0
    if not n:
        return np.zeros(0)
    keep = [np.asarray(t, int) != IGNORE for t in targets]
    target = label_shares(targets, n) if shares is None else np.asarray(shares, float) / np.sum(shares)
    bias = np.zeros(n)
    best, best_gap = bias.copy(), np.inf
    last_gap = np.inf
    for _ in range(iters):
        pred = predicted_shares(logits, bias, window, n, keep)
        gap = float(np.abs(pred - target).sum())
        if gap < best_gap - 1e-12:
            best, best_gap = bias.copy(), gap
        if gap < 1e-3:
            break
        if gap > last_gap:
            step *= 0.5
        last_gap = gap
        bias = bias + step * (np.log(np.maximum(target, floor)) - np.log(np.maximum(pred, floor)))
        bias -= bias.mean()
    return best
