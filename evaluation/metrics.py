"""Numerical measures of motion, pure functions on (T, J, 3) float arrays in metres at `fps`.

Follows the GENEA numerical-evaluation definitions (algorithms.md §7) with fps as a parameter (the public
scripts hard-code 30 fps)."""

from __future__ import annotations

import numpy as np
from scipy.signal import argrelextrema

from tgt_dataset.motion.kinematics import SPEED_BINS, average_acceleration, average_jerk  # noqa: F401 (re-exported)
from tgt_dataset.motion.kinematics import as_motion as _check
from tgt_dataset.motion.kinematics import hellinger, joint_speeds, speed_histogram  # noqa: F401 (re-exported)
from tgt_dataset.skeletons import CANONICAL

ARM_BONES = {  # name -> (parent joint, child joint) on the canonical skeleton
    "l_upper_arm": ("l_shoulder", "l_elbow"), "l_forearm": ("l_elbow", "l_wrist"),
    "r_upper_arm": ("r_shoulder", "r_elbow"), "r_forearm": ("r_elbow", "r_wrist"),
}
def canonical_correlation(a: np.ndarray, b: np.ndarray, max_components: int = 8) -> float:
    """First canonical correlation between two motions of the same length (flattened joints as features).

    Each side is reduced to its top principal components (at most `max_components`, fewer for short clips,
    none of negligible variance); the first canonical correlation is then the largest singular value of
    Qa^T Qb for orthonormal bases Qa, Qb of the two reduced signals."""
    n = min(len(a), len(b))
    if n < 10:
        return float("nan")

    def basis(m):
        x = np.nan_to_num(_check(m)[:n].reshape(n, -1))
        x = x - x.mean(axis=0)
        u, sv, _ = np.linalg.svd(x, full_matrices=False)
        keep = sv > max(sv[0], 1e-12) * 1e-6 if len(sv) else np.zeros(0, bool)
        return u[:, : min(int(keep.sum()), max_components, n // 2)]

    qa, qb = basis(a), basis(b)
    if qa.shape[1] == 0 or qb.shape[1] == 0:
        return 0.0  # a motionless signal correlates with nothing
    return float(min(1.0, np.linalg.svd(qa.T @ qb, compute_uv=False)[0]))


def wrist_speed(motion: np.ndarray, fps: float) -> np.ndarray:
    """(T,) mean speed of the two wrists (first sample copied from the second)."""
    m = _check(motion)
    idx = [CANONICAL.index("l_wrist"), CANONICAL.index("r_wrist")]
    v = np.linalg.norm(np.diff(m[:, idx], axis=0), axis=-1).mean(axis=1) * fps
    return np.concatenate([v[:1], v]) if len(v) else v


def beat_align(motion: np.ndarray, fps: float, audio_onsets_s: np.ndarray, sigma: float = 0.3) -> float:
    """Mean over audio onsets of exp(-d² / 2σ²), d = time to the nearest local minimum of wrist speed."""
    onsets = np.asarray(audio_onsets_s, float)
    if len(onsets) == 0:
        return float("nan")
    v = wrist_speed(motion, fps)
    minima = argrelextrema(v, np.less, order=1)[0] / fps
    if len(minima) == 0:
        return 0.0
    d = np.min(np.abs(onsets[:, None] - minima[None, :]), axis=1)
    return float(np.mean(np.exp(-d ** 2 / (2 * sigma ** 2))))


def diversity(motion: np.ndarray) -> float:
    """Mean absolute deviation of every joint coordinate from the motion's mean pose (metres)."""
    m = _check(motion)
    return float(np.nanmean(np.abs(m - np.nanmean(m, axis=0, keepdims=True))))


def arm_angular_velocity(motion: np.ndarray, fps: float) -> np.ndarray:
    """(T-1, 4) angular speed (rad/s) of the four arm bones' directions."""
    m = _check(motion)
    out = []
    for parent, child in ARM_BONES.values():
        d = m[:, CANONICAL.index(child)] - m[:, CANONICAL.index(parent)]
        d = d / np.maximum(np.linalg.norm(d, axis=-1, keepdims=True), 1e-9)
        cos = np.clip(np.sum(d[1:] * d[:-1], axis=-1), -1.0, 1.0)
        out.append(np.arccos(cos) * fps)
    return np.stack(out, axis=1)


def frechet_distance(mu1, sigma1, mu2, sigma2) -> float:
    """Fréchet distance between two Gaussians (the FID/FGD formula)."""
    from scipy import linalg

    diff = mu1 - mu2
    covmean = linalg.sqrtm(sigma1 @ sigma2)
    if not np.isfinite(covmean).all():
        eps = np.eye(len(sigma1)) * 1e-6
        covmean = linalg.sqrtm((sigma1 + eps) @ (sigma2 + eps))
    covmean = np.real(covmean)
    return max(0.0, float(diff @ diff + np.trace(sigma1) + np.trace(sigma2) - 2 * np.trace(covmean)))


def gaussian_of(features: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    f = np.asarray(features, float)
    return f.mean(axis=0), np.cov(f, rowvar=False) + np.eye(f.shape[1]) * 1e-6
