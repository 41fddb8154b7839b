"""The post-processing of per-word logits, numpy only: what the readers apply and what a user who loads a
saved model folder with transformers alone applies (see model_folder).

Gesture-type classifier: word logits -> `softmax` -> `smooth_probs` over a centred window of words -> argmax
is the type. Word selector: `sigmoid` of the word's logit. When the token logits come from
`AutoModelForTokenClassification`, `word_logits_from_token_logits` pools them per word first (the mean of each
word's sub-token logits) and `word_probs_from_token_logits` does the classifier's whole chain."""

from __future__ import annotations

import numpy as np


def softmax(x: np.ndarray, axis: int = -1) -> np.ndarray:
    z = np.exp(x - x.max(axis=axis, keepdims=True))
    return z / z.sum(axis=axis, keepdims=True)


def sigmoid(x: np.ndarray) -> np.ndarray:
    return 1.0 / (1.0 + np.exp(-x))


def smooth_probs(probs: np.ndarray, window: int) -> np.ndarray:
    """Sliding-window smoothing over words: row i becomes the mean of rows i-l .. i+r (l = (window-1)//2,
    r = window-1-l), the window clipped at the text's ends. window <= 1 returns a copy."""
    probs = np.asarray(probs, float)
    n = len(probs)
    if window <= 1 or n == 0:
        return probs.copy()
    left = (window - 1) // 2
    right = window - 1 - left
    c = np.vstack([np.zeros((1,) + probs.shape[1:]), np.cumsum(probs, axis=0)])
    i = np.arange(n)
    lo, hi = np.maximum(i - left, 0), np.minimum(i + right + 1, n)
    return (c[hi] - c[lo]) / (hi - lo)[:, None]


def word_logits_from_token_logits(token_logits, word_ids: list, n_words: int | None = None) -> np.ndarray:
    """(T, C) token logits and a tokenizer's word_ids() (None for special tokens) -> (W, C) mean per word."""
    if hasattr(token_logits, "detach"):  # a torch tensor
        token_logits = token_logits.detach().float().cpu().numpy()
    x = np.asarray(token_logits, float)
    ids = np.array([-1 if w is None else int(w) for w in word_ids])
    n = int(ids.max()) + 1 if n_words is None else n_words
    out = np.zeros((n, x.shape[-1]))
    np.add.at(out, ids[ids >= 0], x[ids >= 0])
    counts = np.bincount(ids[ids >= 0], minlength=n)[:, None]
    return out / np.maximum(counts, 1)


def word_probs_from_token_logits(token_logits, word_ids: list, window: int = 5, bias=None) -> np.ndarray:
    """The classifier's post-processing: pooled word logits (+ the calibration bias, config.type_bias) -> softmax
    -> window smoothing (argmax = type)."""
    logits = word_logits_from_token_logits(token_logits, word_ids)
    return smooth_probs(softmax(logits + (np.asarray(bias, float) if bias is not None else 0.0)), window)
