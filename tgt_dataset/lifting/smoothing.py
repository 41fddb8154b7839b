"""Confidence-weighted temporal filters for pose sequences (T, J, D) with NaN for missing values:

- `whittaker`: the Whittaker-Henderson smoother, minimising sum_t w_t (x_t - y_t)^2 + lam * sum_t (d^k x_t)^2
  per joint coordinate (k = `order`, 3 penalises jerk). It is the discrete smoothing spline, and the same
  estimate as the Rauch-Tung-Striebel smoother of a (k-1)-times integrated random walk whose measurement
  variance is 1 / w_t: offline, zero-phase, it also fills gaps (weight 0) with the smooth curve.
  Solved as one banded symmetric system per joint (scipy `solveh_banded`), O(T).
- `one_euro`: the One-Euro filter (Casiez et al. 2012), causal, with its cutoff raised by the speed;
  confidence-weighted here by scaling the smoothing factor with the weight (a low-confidence sample moves the
  estimate less). Missing samples hold the last estimate.
- `savgol`: Savitzky-Golay (the former default, `ingest.clean.savgol_smooth`).
"""

from __future__ import annotations

import numpy as np
from scipy.linalg import solveh_banded
from scipy.sparse import diags

from tgt_dataset.errors import TgtError

FILTERS = ("none", "savgol", "one_euro", "whittaker")


def _difference_bands(t: int, order: int) -> np.ndarray:
    """Upper banded form (order + 1, t) of D^T D, D the (t - order, t) order-th difference matrix."""
    coef = np.array([1.0])
    for _ in range(order):
        coef = np.convolve(coef, [1.0, -1.0])
    d = diags([np.full(t - order, c) for c in coef], offsets=list(range(order + 1)), shape=(t - order, t))
    p = (d.T @ d).todia()
    bands = np.zeros((order + 1, t))
    for k in range(order + 1):
        diag = p.diagonal(k)
        bands[order - k, k:] = diag
    return bands


def whittaker(x: np.ndarray, weights: np.ndarray | None = None, lam: float = 10.0, order: int = 3,
              floor: float = 1e-3) -> np.ndarray:
    """x (T, J, D) with NaN for missing; weights (T, J) >= 0 (confidence; None = 1). Missing or zero-weight
    samples are filled from the neighbours; a joint with no weight at all stays NaN. Returns float64."""
    x = np.asarray(x, dtype=np.float64)
    if x.ndim != 3:
        raise TgtError(f"whittaker expects (frames, joints, dims), got {x.shape}")
    if lam < 0 or order < 1:
        raise TgtError(f"whittaker: lam must be >= 0 and order >= 1, got lam={lam} order={order}")
    t, nj, _ = x.shape
    out = np.array(x, copy=True)
    if t <= order + 1 or lam == 0:
        return out
    w = np.ones((t, nj)) if weights is None else np.clip(np.nan_to_num(np.asarray(weights, np.float64)), 0, None)
    have = np.isfinite(x).all(-1)
    w = np.where(have, np.maximum(w, floor) if weights is not None else w, 0.0)
    bands = lam * _difference_bands(t, order)
    for j in range(nj):
        if w[:, j].sum() <= 0 or have[:, j].sum() <= order:
            out[:, j] = np.nan
            continue
        ab = bands.copy()
        ab[order] += w[:, j]
        rhs = w[:, j, None] * np.nan_to_num(x[:, j])
        try:
            out[:, j] = solveh_banded(ab, rhs, check_finite=False)
        except np.linalg.LinAlgError:  # too few weighted samples for a unique solution: keep the input
            out[:, j] = x[:, j]
    return out


def _alpha(cutoff, fps: float):
    tau = 1.0 / (2 * np.pi * cutoff)
    return 1.0 / (1.0 + tau * fps)


def one_euro(x: np.ndarray, fps: float, weights: np.ndarray | None = None, min_cutoff: float = 1.0,
             beta: float = 0.5, d_cutoff: float = 1.0) -> np.ndarray:
    """x (T, J, D) -> One-Euro filtered (T, J, D), causal. `beta` is per unit of x per second (metres or
    pixels: scale it with the data). Missing samples keep the previous estimate (NaN before the first)."""
    x = np.asarray(x, dtype=np.float64)
    if x.ndim != 3:
        raise TgtError(f"one_euro expects (frames, joints, dims), got {x.shape}")
    if min_cutoff <= 0 or d_cutoff <= 0 or beta < 0 or fps <= 0:
        raise TgtError("one_euro: min_cutoff, d_cutoff and fps must be positive, beta >= 0")
    t = len(x)
    out = np.full_like(x, np.nan)
    w = np.ones(x.shape[:2]) if weights is None else np.clip(np.nan_to_num(np.asarray(weights, np.float64)), 0, 1)
    est = np.full(x.shape[1:], np.nan)
    dx = np.zeros(x.shape[1:])
    a_d = _alpha(d_cutoff, fps)
    for i in range(t):
        xi = x[i]
        seen = np.isfinite(xi)
        first = seen & ~np.isfinite(est)
        est = np.where(first, xi, est)
        upd = seen & ~first
        raw_d = np.where(upd, (np.nan_to_num(xi) - np.nan_to_num(est)) * fps, 0.0)
        dx = np.where(upd, dx + a_d * (raw_d - dx), dx)
        speed = np.linalg.norm(dx, axis=-1, keepdims=True)
        a = _alpha(min_cutoff + beta * speed, fps) * w[i][:, None]
        est = np.where(upd, est + a * (np.nan_to_num(xi) - np.nan_to_num(est)), est)
        out[i] = est
    return out


def apply_filter(kind: str, x: np.ndarray, fps: float, weights: np.ndarray | None = None, lam: float = 10.0,
                 savgol_window: int = 5, min_cutoff: float = 1.0, beta: float = 0.5) -> np.ndarray:
    """One of FILTERS on (T, J, D); NaN stays NaN for savgol and none."""
    if kind == "none":
        return np.asarray(x, dtype=np.float64).copy()
    if kind == "whittaker":
        return whittaker(x, weights, lam)
    if kind == "one_euro":
        return one_euro(x, fps, weights, min_cutoff, beta)
    if kind == "savgol":
        from tgt_dataset.ingest.clean import savgol_smooth
        if savgol_window > 2 and len(x) >= savgol_window:
            return savgol_smooth(np.asarray(x, dtype=np.float64), savgol_window, 2).astype(np.float64)
        return np.asarray(x, dtype=np.float64).copy()
    raise TgtError(f"unknown filter {kind!r}; expected one of {', '.join(FILTERS)}")
