"""Time series on (T, ...) arrays: gap filling and linear resampling (to a rate, from recorded times, to a length).

Pure numpy. Axis 0 is time in frames; every other axis is carried along (joints, coordinates). A missing value
is NaN unless a caller passes its own `missing` mask. Resampling blends the two frames around each new time,
(1 - w) * x[lo] + w * x[hi] with w in [0, 1], computed in float64 (or `dtype`) and returned in x's dtype; gap
filling does the same, or np.interp's arithmetic where the ends are held (see `fill_gaps`). The parameters
that differ between callers (ingest, lifting, Labanotation, libraries, study) say what each one's stored
outputs were made with, so moving them here changed no number.

Where a new time falls exactly on an input frame (w = 0 or 1), `exact_frames=True` copies that frame, so a
missing neighbour does not leak in; with False it is blended with weight 0 and NaN in either frame around it
gives NaN (0 * NaN is NaN), which is what some stored outputs were made with.
"""

from __future__ import annotations

import numpy as np

ENDS = ("hold", "leave")
COMBINE = ("linear", "min")
SHORTEN = ("drop", "interpolate")


def _blend(a: np.ndarray, b: np.ndarray, w: np.ndarray, exact_frames: bool) -> np.ndarray:
    """(1 - w) * a + w * b for frames a = x[lo], b = x[hi]; w (N,) is broadcast over the trailing axes."""
    w = w.reshape((-1,) + (1,) * (a.ndim - 1))
    out = (1 - w) * a + w * b
    if exact_frames:
        on_a, on_b = w.reshape(-1) == 0, w.reshape(-1) == 1
        out[on_a], out[on_b] = a[on_a], b[on_b]
    return out


def fill_gaps(x, max_gap: int | None = None, *, ends: str = "hold",
              missing: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Fill runs of missing frames by linear interpolation in time between the observations on either side.

    x: (T, ...). missing: a bool mask whose shape is the first axes of x's, default np.isnan(x) (every value on
    its own); a mask of shape x.shape[:-1] (e.g. np.isnan(x).any(-1)) makes each (..., D) point one sample: it
    is missing when any coordinate is, and all of its coordinates are filled together. A run is filled only if
    it has at most `max_gap` frames (None: any length; 0 or less: none). ends: "hold" also fills a run at the
    start or end with the nearest observation; "leave" keeps those missing. A sample never observed stays as it
    is, and so does every sample not filled.
    Arithmetic: with "hold", np.interp's (the slope form); with "leave", (1 - w) * before + w * after. They
    differ in the last bit only; each is the one its callers' stored outputs were made with.
    Returns (values, filled): values a copy in x's float dtype (float64 for other dtypes), filled a bool
    array of the mask's shape, True where a value was filled."""
    if ends not in ENDS:
        raise ValueError(f"ends must be one of {ENDS}, got {ends!r}")
    out = np.array(x, copy=True)
    if not np.issubdtype(out.dtype, np.floating):
        out = out.astype(np.float64)
    miss = np.isnan(out) if missing is None else np.asarray(missing, dtype=bool)
    if miss.ndim == 0 or miss.shape != out.shape[:miss.ndim]:
        raise ValueError(f"missing mask {miss.shape} does not match the first axes of {out.shape}")
    filled = np.zeros(miss.shape, dtype=bool)
    t = out.shape[0]
    if t == 0 or not miss.any() or (max_gap is not None and max_gap <= 0):
        return out, filled
    m = miss.reshape(t, -1)  # (T, C): one column per sample
    vals = out.reshape(t, m.shape[1], -1)  # (T, C, K): a view, written in place
    frame = np.arange(t)[:, None]
    prev = np.maximum.accumulate(np.where(m, -1, frame), axis=0)  # last observed frame at or before (-1: none)
    nxt = np.minimum.accumulate(np.where(m, t, frame)[::-1], axis=0)[::-1]  # first observed at or after (t: none)
    fill = m & ((prev >= 0) | (nxt < t)) if ends == "hold" else m & (prev >= 0) & (nxt < t)
    if max_gap is not None:
        fill &= (nxt - prev - 1) <= max_gap  # the length of the run each sample is in
    if ends == "hold":
        for c in np.flatnonzero(fill.any(axis=0)):
            at, seen = np.flatnonzero(fill[:, c]), np.flatnonzero(~m[:, c])
            for k in range(vals.shape[2]):
                vals[at, c, k] = np.interp(at, seen, vals[seen, c, k])
    else:
        ti, ci = np.nonzero(fill)
        p, n = prev[ti, ci], nxt[ti, ci]
        vals[ti, ci] = _blend(vals[p, ci], vals[n, ci], (ti - p) / (n - p), exact_frames=False)
    filled[...] = fill.reshape(miss.shape)
    return out, filled


def resample_rate(x, fps_in: float, fps_out: float, *, exact_frames: bool = True) -> np.ndarray:
    """Regular frames at fps_in -> regular frames at fps_out, both starting at time 0 and ending at the last
    frame at or before the input's last time (1e-9 output frames of slack). Linear between the two input
    frames around each new time: NaN where either is NaN (see the module note for exact_frames). Equal rates
    or fewer than 2 frames: x itself is returned. Output in x's dtype."""
    x = np.asarray(x)
    if abs(fps_in - fps_out) < 1e-9 or len(x) < 2:
        return x
    t_in = np.arange(len(x)) / fps_in
    t_out = np.arange(int(np.floor(t_in[-1] * fps_out + 1e-9)) + 1) / fps_out
    lo = np.clip(np.searchsorted(t_in, t_out, side="right") - 1, 0, len(t_in) - 2)
    w = (t_out - t_in[lo]) * fps_in  # the known frame period: not t_in[lo + 1] - t_in[lo], which rounds
    return _blend(x[lo], x[lo + 1], w, exact_frames).astype(x.dtype, copy=False)


def resample_times(times_s, x, fps: float, *, combine: str = "linear") -> tuple[np.ndarray, np.ndarray]:
    """Frames recorded at increasing times_s (seconds, irregular) -> regular frames at t0 + k / fps for
    k = 0 .. while <= the last time (1e-6 frames of slack). Returns (new_times, values in x's dtype).

    combine: "linear" blends the two recorded frames around each new time (NaN where either is NaN);
    "min" takes the smaller of the two (confidences, tracking states). A new time on a recorded frame (w within
    np.isclose of 0 or 1) takes that frame as is. Repeated times are allowed (never divided by)."""
    if combine not in COMBINE:
        raise ValueError(f"combine must be one of {COMBINE}, got {combine!r}")
    times_s, x = np.asarray(times_s), np.asarray(x)
    t0, t1 = float(times_s[0]), float(times_s[-1])
    n = int(np.floor((t1 - t0) * fps + 1e-6)) + 1
    new_t = t0 + np.arange(n) / fps
    if len(times_s) == 1:
        return new_t, x[:1].copy()
    hi = np.clip(np.searchsorted(times_s, new_t, side="right"), 1, len(times_s) - 1)
    lo = hi - 1
    span = times_s[hi] - times_s[lo]
    w = np.clip(np.where(span > 0, (new_t - times_s[lo]) / np.where(span > 0, span, 1), 0.0), 0.0, 1.0)
    if combine == "min":
        out = np.minimum(x[lo], x[hi])
    else:
        out = _blend(x[lo], x[hi], w, exact_frames=False)
    for on, idx in ((np.isclose(w, 0.0), lo), (np.isclose(w, 1.0), hi)):
        out[on] = x[idx[on]]
    return new_t, out.astype(x.dtype, copy=False)


def sample_frames(x, s, *, exact_frames: bool = True, dtype=np.float64) -> np.ndarray:
    """x (T, ...) read at fractional frame positions s (N,), clipped to [0, T - 1]: linear between frames
    floor(s) and the next. dtype: the weights' float type and so the arithmetic's (float32 reproduces the
    library clips, which were always resampled in float32). Output in x's dtype."""
    x = np.asarray(x)
    s = np.clip(np.asarray(s, dtype=np.float64), 0, x.shape[0] - 1)
    lo = np.clip(np.floor(s).astype(np.int64), 0, max(x.shape[0] - 2, 0))
    hi = np.minimum(lo + 1, x.shape[0] - 1)
    return _blend(x[lo], x[hi], (s - lo).astype(dtype), exact_frames).astype(x.dtype, copy=False)


def resample_length(x, n_out: int, *, shorten: str = "drop", exact_frames: bool = True,
                    dtype=np.float64) -> np.ndarray:
    """Stretch or shrink x (T, ...) to n_out frames, its first and last frames kept, evenly in time.

    shorten: when n_out < T, "drop" keeps the nearest original frames (rounded positions, no blending),
    "interpolate" blends as when stretching. Equal lengths: a copy. Fewer than 2 input frames: the first frame
    repeated. exact_frames and dtype: as `sample_frames`."""
    if shorten not in SHORTEN:
        raise ValueError(f"shorten must be one of {SHORTEN}, got {shorten!r}")
    x = np.asarray(x)
    n_in, n_out = x.shape[0], max(int(n_out), 0)
    if n_out == n_in:
        return x.copy()
    if n_in < 2:
        return np.repeat(x[:1], n_out, axis=0)
    s = np.linspace(0.0, n_in - 1, n_out)
    if shorten == "drop" and n_out < n_in:
        s = np.floor(s + 0.5)
    return sample_frames(x, s, exact_frames=exact_frames, dtype=dtype)
