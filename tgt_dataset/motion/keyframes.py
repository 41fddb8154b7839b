"""Keyframes from the motion energy of both hands: LabanEditor's "total" algorithm (its default) and "naive".

total: smooth each wrist track with a normalised Gaussian (window 31 frames, sigma 5, edges replicated);
velocity and acceleration by backward differences over the frame times (the first sample copied from the
second); per hand the RMS over x, y, z; each of the four series min-max normalised to [0, 1];
E = a_left + a_right - v_left - v_right (high where the hands stop or turn). Keyframes are the maxima of an
alternating max/min peak detector with delta 1e-6, plus the last frame.

LabanEditor also means to add the first frame, but its JSON writer names that keyframe "Position0" and the
first peak overwrites it, so its published scores lack it (docs/decisions/labanotation.md); include_first=True
keeps it.
"""

from __future__ import annotations

import numpy as np
from scipy.ndimage import correlate1d

# LabanEditor's time base: after filling gaps, frame i is at 1 + 33 * i ms.
GAP_MS = 40  # a gap longer than this (whole ms) gets filled
GAP_STEP_MS = 30  # a gap of g ms is cut into int(g / 30) steps
FRAME_MS = 33
FIRST_MS = 1
PEAK_DELTA = 1e-6


def fill_gaps(timestamps_ms, positions, in_ticks: bool = True) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """LabanEditor's gap filling and time base.

    A gap of g whole ms > 40 between two frames gets int(g / 30) - 1 frames linearly interpolated between
    them. Returns (times_ms (N,) float64 = 1 + 33 * index, positions (N, ...) float64, filled (N,) bool).

    in_ticks=False (a CSV that held milliseconds): LabanEditor then keeps the recorded times (first frame at
    1 ms, the others relative to it) and fills nothing, its gap test being in ticks; so do we."""
    t = np.asarray(timestamps_ms, dtype=np.float64)
    p = np.asarray(positions, dtype=np.float64)
    if t.shape[0] != p.shape[0]:
        raise ValueError(f"{t.shape[0]} timestamps for {p.shape[0]} frames")
    if not in_ticks:
        times = t - t[0] if t.shape[0] else t.copy()
        if t.shape[0]:
            times[0] = FIRST_MS
        return times, p.copy(), np.zeros(t.shape[0], dtype=bool)
    gap = np.floor(np.round(np.diff(t), 6))  # whole ms, as LabanEditor's integer division gives
    extra = np.where(gap > GAP_MS, np.floor(gap / GAP_STEP_MS).astype(np.int64) - 1, 0).clip(min=0)
    if t.shape[0] == 0 or not extra.any():
        n = t.shape[0]
        return FIRST_MS + FRAME_MS * np.arange(n, dtype=np.float64), p.copy(), np.zeros(n, dtype=bool)
    # each real frame i >= 1 is preceded by extra[i-1] filled frames at fractions j / (extra + 1)
    group = np.concatenate([[1], extra + 1])
    src = np.repeat(np.arange(t.shape[0]), group)  # the real frame each output frame belongs to
    step = np.arange(src.shape[0]) - np.repeat(np.cumsum(group) - group, group) + 1  # 1..group
    filled = step < group[src]
    frac = (step / group[src])[filled]
    out = p[src].copy()
    hi = src[filled]
    w = frac.reshape((-1,) + (1,) * (p.ndim - 1))
    out[filled] = p[hi - 1] + (p[hi] - p[hi - 1]) * w
    return FIRST_MS + FRAME_MS * np.arange(out.shape[0], dtype=np.float64), out, filled


def gaussian_kernel(window: int = 31, sigma: float = 5.0) -> np.ndarray:
    """Normalised Gaussian of `window` taps (odd) centred on the middle one."""
    if window < 1 or window % 2 == 0:
        raise ValueError(f"window must be an odd number of frames, got {window}")
    if sigma <= 0:
        raise ValueError(f"sigma must be positive, got {sigma}")
    x = np.arange(window) - window // 2
    g = np.exp(-(x * x) / (2.0 * sigma * sigma))
    return g / g.sum()


def smooth(x, window: int = 31, sigma: float = 5.0) -> np.ndarray:
    """Gaussian smoothing along axis 0 with edges padded by replication (same length out)."""
    return correlate1d(np.asarray(x, dtype=np.float64), gaussian_kernel(window, sigma), axis=0, mode="nearest")


def backward_difference(x, times_ms) -> np.ndarray:
    """(x[i] - x[i-1]) / (t[i] - t[i-1]); the first sample copied from the second."""
    x = np.asarray(x, dtype=np.float64)
    t = np.asarray(times_ms, dtype=np.float64)
    out = np.zeros_like(x)
    if x.shape[0] < 2:
        return out
    dt = np.diff(t)
    if (dt <= 0).any():  # repeated or backward times: use the typical step rather than divide by zero
        ok = dt[dt > 0]
        dt = np.where(dt > 0, dt, np.median(ok) if ok.size else 1.0)
    dt = dt.reshape((-1,) + (1,) * (x.ndim - 1))
    out[1:] = (x[1:] - x[:-1]) / dt
    out[0] = out[1]
    return out


def _minmax(e: np.ndarray) -> np.ndarray:
    span = e.max() - e.min()
    return (e - e.min()) / span if span > 0 else np.zeros_like(e)  # a still hand contributes nothing


def motion_energy(wrist_l, wrist_r, times_ms, window: int = 31, sigma: float = 5.0) -> np.ndarray:
    """(T, 3) wrist tracks -> (T,) energy a_l + a_r - v_l - v_r of the normalised RMS speeds."""
    energy = np.zeros(np.asarray(times_ms).shape[0])
    for wrist in (wrist_l, wrist_r):
        v = backward_difference(smooth(wrist, window, sigma), times_ms)
        a = backward_difference(v, times_ms)
        energy += _minmax(np.sqrt((a * a).mean(axis=1))) - _minmax(np.sqrt((v * v).mean(axis=1)))
    return energy


def peak_indices(energy, delta: float = PEAK_DELTA) -> np.ndarray:
    """Maxima of LabanEditor's alternating max/min detector (it looks for a minimum first; a maximum counts
    once the curve falls delta below it; ties go to the first frame).

    Exact, but the scan runs only over turning points: inside a monotone run nothing can be recorded."""
    e = np.asarray(energy, dtype=np.float64)
    if e.ndim != 1:
        raise ValueError(f"energy must be 1-D, got shape {e.shape}")
    if np.isnan(e).any():
        raise ValueError("energy has NaN values (fill missing joints first)")
    if e.shape[0] < 2:
        return np.zeros(0, dtype=np.int64)
    keep = np.concatenate([[True], e[1:] != e[:-1]])  # first frame of each run of equal values
    idx = np.flatnonzero(keep)
    u = e[idx]
    if u.shape[0] > 2:
        s = np.sign(np.diff(u))
        turn = np.concatenate([[0], np.flatnonzero(s[1:] != s[:-1]) + 1, [u.shape[0] - 1]])
        idx, u = idx[turn], u[turn]
    data = u.tolist()
    peaks = []
    mx_pos = mn_pos = 0
    mx = mn = data[0]
    looking_for_max = False
    i = 0
    while i < len(data):
        d = data[i]
        if d > mx:
            mx_pos, mx = i, d
        if d < mn:
            mn_pos, mn = i, d
        if looking_for_max and d < mx - delta:
            peaks.append(mx_pos)
            looking_for_max = False
            i, mn, mn_pos = mx_pos, data[mx_pos], mx_pos
        elif not looking_for_max and d > mn + delta:
            looking_for_max = True
            i, mx, mx_pos = mn_pos, data[mn_pos], mn_pos
        i += 1
    return idx[np.asarray(peaks, dtype=np.int64)] if peaks else np.zeros(0, dtype=np.int64)


def total_keyframes(wrist_l, wrist_r, times_ms, window: int = 31, sigma: float = 5.0,
                    include_first: bool = False) -> np.ndarray:
    """Frame indices of the "total" keyframes: energy peaks plus the last frame (and frame 0 if asked)."""
    n = np.asarray(times_ms).shape[0]
    if n == 0:
        return np.zeros(0, dtype=np.int64)
    peaks = peak_indices(motion_energy(wrist_l, wrist_r, times_ms, window, sigma))
    extra = [n - 1] + ([0] if include_first else [])
    return np.unique(np.concatenate([peaks, extra])).astype(np.int64)


def naive_keyframes(n_frames: int) -> np.ndarray:
    """LabanEditor's "naive" algorithm: every frame is a keyframe."""
    return np.arange(int(n_frames), dtype=np.int64)
