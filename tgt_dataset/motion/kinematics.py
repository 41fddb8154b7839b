"""Kinematic statistics of motion, pure functions on (T, J, 3) float arrays in metres at `fps`: acceleration,
jerk, joint speeds and their histogram, and the Hellinger distance of two histograms. `tgt eval motion`
(evaluation/metrics.py, which re-exports them) and the libraries' motion statistics (library_build/
motion_stats.py) share them, so both speak of the same numbers."""

from __future__ import annotations

import numpy as np

SPEED_BINS = np.linspace(0.0, 3.0, 31)  # m/s; faster samples land in the last bin


def as_motion(m: np.ndarray) -> np.ndarray:
    m = np.asarray(m, dtype=np.float64)
    if m.ndim != 3 or m.shape[-1] != 3:
        raise ValueError(f"motion must be (frames, joints, 3), got {m.shape}")
    return m


def average_acceleration(motion: np.ndarray, fps: float) -> float:
    """Mean L2 norm of the second difference × fps², over joints and frames (m/s²)."""
    m = as_motion(motion)
    if len(m) < 3:
        return float("nan")
    return float(np.nanmean(np.linalg.norm(np.diff(m, n=2, axis=0), axis=-1)) * fps ** 2)


def average_jerk(motion: np.ndarray, fps: float) -> float:
    """Mean L2 norm of the third difference × fps³ (m/s³)."""
    m = as_motion(motion)
    if len(m) < 4:
        return float("nan")
    return float(np.nanmean(np.linalg.norm(np.diff(m, n=3, axis=0), axis=-1)) * fps ** 3)


def joint_speeds(motion: np.ndarray, fps: float) -> np.ndarray:
    """(T-1, J) speed of every joint in m/s."""
    m = as_motion(motion)
    return np.linalg.norm(np.diff(m, axis=0), axis=-1) * fps


def speed_histogram(motion: np.ndarray, fps: float, bins: np.ndarray = SPEED_BINS) -> np.ndarray:
    """Normalised histogram of joint speeds (all joints pooled); the last bin takes everything faster."""
    s = joint_speeds(motion, fps).ravel()
    s = np.clip(s[np.isfinite(s)], bins[0], bins[-1] - 1e-9)
    h, _ = np.histogram(s, bins=bins)
    return h / max(h.sum(), 1)


def hellinger(p: np.ndarray, q: np.ndarray) -> float:
    """sqrt(1 - Σ sqrt(p q)) for two normalised histograms."""
    p = np.asarray(p, float) / max(np.sum(p), 1e-12)
    q = np.asarray(q, float) / max(np.sum(q), 1e-12)
    return float(np.sqrt(max(0.0, 1.0 - np.sum(np.sqrt(p * q)))))
