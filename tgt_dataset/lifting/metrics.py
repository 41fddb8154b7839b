"""Pose error metrics in metres (callers convert to mm): MPJPE after root alignment and P-MPJPE after a
per-frame similarity Procrustes fit. Missing ground-truth joints (NaN) are left out, never counted as 0."""

from __future__ import annotations

import numpy as np

from tgt_dataset.errors import TgtError


def _valid(pred: np.ndarray, gt: np.ndarray, mask: np.ndarray | None) -> np.ndarray:
    if pred.shape != gt.shape or pred.ndim != 3 or pred.shape[-1] != 3:
        raise TgtError(f"pred and gt must both be (N, J, 3), got {pred.shape} and {gt.shape}")
    ok = np.isfinite(gt).all(-1) & np.isfinite(pred).all(-1)
    if mask is not None:
        ok &= np.asarray(mask, dtype=bool)
    return ok


def joint_errors(pred: np.ndarray, gt: np.ndarray, mask: np.ndarray | None = None) -> np.ndarray:
    """(N, J) Euclidean error per joint, NaN where not scored."""
    ok = _valid(pred, gt, mask)
    err = np.linalg.norm(np.nan_to_num(pred) - np.nan_to_num(gt), axis=-1)
    return np.where(ok, err, np.nan)


def mpjpe(pred: np.ndarray, gt: np.ndarray, mask: np.ndarray | None = None) -> tuple[float, np.ndarray]:
    """Mean over scored (frame, joint) pairs, and per joint (J,). Both poses must share their root."""
    e = joint_errors(pred, gt, mask)
    with np.errstate(invalid="ignore"), _quiet():
        per_joint = np.nanmean(e, axis=0)
    return (float(np.nanmean(e)) if np.isfinite(e).any() else float("nan")), per_joint


def procrustes_align(pred: np.ndarray, gt: np.ndarray, mask: np.ndarray | None = None) -> np.ndarray:
    """Per frame, the similarity transform (scale, rotation, translation) of pred that best fits gt over the
    scored joints (Umeyama's solution, no reflection). pred, gt (N, J, 3) -> aligned pred (N, J, 3)."""
    ok = _valid(pred, gt, mask).astype(np.float64)
    w = ok / np.maximum(ok.sum(1, keepdims=True), 1.0)
    x, y = np.nan_to_num(pred.astype(np.float64)), np.nan_to_num(gt.astype(np.float64))
    mx = np.einsum("nj,njd->nd", w, x)
    my = np.einsum("nj,njd->nd", w, y)
    xc, yc = x - mx[:, None], y - my[:, None]
    cov = np.einsum("nj,nja,njb->nab", w, yc, xc)  # (N, 3, 3) gt x pred
    u, s, vt = np.linalg.svd(cov)
    d = np.sign(np.linalg.det(u @ vt))
    fix = np.ones((len(x), 3))
    fix[:, 2] = d
    rot = u @ (fix[:, :, None] * vt)
    var_x = np.einsum("nj,njd->n", w, xc ** 2)
    scale = (s * fix).sum(1) / np.maximum(var_x, 1e-12)
    out = scale[:, None, None] * np.einsum("nab,njb->nja", rot, xc) + my[:, None]
    out[ok.sum(1) < 3] = np.nan  # fewer than 3 joints: no unique fit
    return np.where(np.isnan(pred), np.nan, out)


def p_mpjpe(pred: np.ndarray, gt: np.ndarray, mask: np.ndarray | None = None) -> tuple[float, np.ndarray]:
    return mpjpe(procrustes_align(pred, gt, mask), gt, mask)


class _quiet:
    """Silence numpy's 'mean of empty slice' for joints that are never scored."""

    def __enter__(self):
        import warnings
        self._w = warnings.catch_warnings()
        self._w.__enter__()
        warnings.simplefilter("ignore", RuntimeWarning)

    def __exit__(self, *a):
        self._w.__exit__(*a)


# -- motion measures (what per-frame errors do not see: jitter) ---------------------------------------------
def mpjve(pred: np.ndarray, gt: np.ndarray, mask: np.ndarray | None = None) -> float:
    """Mean per-joint velocity error (Pavllo et al. 2019): the mean L2 norm of the difference of the first
    time differences, metres per frame, over (frame pair, joint) where both frames are scored. One clip."""
    ok = _valid(pred, gt, mask)
    both = ok[1:] & ok[:-1]
    if not both.any():
        return float("nan")
    dv = np.diff(np.nan_to_num(pred.astype(np.float64)), axis=0) - np.diff(np.nan_to_num(gt.astype(np.float64)), axis=0)
    return float(np.linalg.norm(dv, axis=-1)[both].mean())


def derivative_norm(x: np.ndarray, fps: float, order: int) -> tuple[float, int]:
    """Sum of the L2 norms of the order-th time difference times fps^order (m/s^order for metres), over joints
    and frames where every sample it needs is finite, and how many there are. (T, J, 3) -> (sum, count)."""
    x = np.asarray(x, dtype=np.float64)
    if len(x) <= order:
        return 0.0, 0
    d = np.diff(x, n=order, axis=0)
    n = np.linalg.norm(d, axis=-1) * float(fps) ** order
    ok = np.isfinite(n)
    return float(n[ok].sum()), int(ok.sum())


def mean_jerk(x: np.ndarray, fps: float) -> float:
    """Mean L2 norm of the third difference x fps^3 over joints and frames (m/s^3), as docs/evaluation.md."""
    s, n = derivative_norm(x, fps, 3)
    return s / n if n else float("nan")


def mean_acceleration(x: np.ndarray, fps: float) -> float:
    s, n = derivative_norm(x, fps, 2)
    return s / n if n else float("nan")
