"""Time warping that puts chosen keyframes on target frames, and merging of consecutive gestures.

warp_to_keyframes: piecewise linear in time between anchors (the keyframes, plus the first and last frames).
A piece that gets longer is filled by linear interpolation between the original frames; a piece that gets
shorter keeps evenly spaced original frames and drops the rest (`shorten="drop"`, the authors' rule) or, with
`shorten="interpolate"`, is sampled at its even spacing by the same linear interpolation (no uneven frame
steps, so less jerk). Each source keyframe lands exactly (bit for bit) on its target frame.

merge_gestures: consecutive gestures joined end to start; the first `blend` frames of each following gesture
are replaced by a linear interpolation from the previous gesture's last frame, so the total length is the
sum of the lengths (the timing set by speech is kept); optional Gaussian smoothing and a closing rest pose.
"""

from __future__ import annotations

import numpy as np
from scipy.ndimage import gaussian_filter1d

from tgt_dataset.timeseries import sample_frames


def warp_to_keyframes(motion, source_keys, target_keys, n_out: int | None = None, shorten: str = "drop") -> np.ndarray:
    """(T, ...) motion, (K,) source keyframe indices, (K,) target frame indices -> (n_out, ...) motion.

    Frames before the first keyframe and after the last are warped with the same rule between the ends:
    n_out defaults to keeping the tail after the last keyframe as long as it was."""
    x = np.asarray(motion)
    n_in = x.shape[0]
    src = np.asarray(source_keys, dtype=np.int64).reshape(-1)
    dst = np.asarray(target_keys, dtype=np.int64).reshape(-1)
    if src.shape != dst.shape:
        raise ValueError(f"{src.size} source keyframes but {dst.size} targets")
    if shorten not in ("drop", "interpolate"):
        raise ValueError(f"shorten must be drop or interpolate, got {shorten!r}")
    if n_in == 0:
        raise ValueError("empty motion")
    if n_out is None:
        n_out = int(dst[-1] + (n_in - 1 - src[-1]) + 1) if src.size else n_in
    if src.size and (np.any(np.diff(src) <= 0) or np.any(np.diff(dst) <= 0)):
        raise ValueError("keyframes and targets must be strictly increasing")
    if src.size and (src[0] < 0 or src[-1] >= n_in or dst[0] < 0 or dst[-1] >= n_out):
        raise ValueError(f"keyframes must lie in [0, {n_in}) and targets in [0, {n_out})")
    # anchors: the ends join unless a keyframe already sits there
    a_src, a_dst = list(src), list(dst)
    if not a_dst or a_dst[0] > 0:
        a_src, a_dst = [0] + a_src, [0] + a_dst
    if a_dst[-1] < n_out - 1:
        a_src, a_dst = a_src + [n_in - 1], a_dst + [n_out - 1]
    a_src, a_dst = np.array(a_src, dtype=np.float64), np.array(a_dst, dtype=np.float64)
    f = np.arange(n_out, dtype=np.float64)
    s = np.interp(f, a_dst, a_src) if a_dst.size > 1 else np.full(n_out, a_src[0])
    # shortened pieces: drop frames (round to an original frame); lengthened ones: interpolate
    piece = np.clip(np.searchsorted(a_dst, f, side="right") - 1, 0, max(a_dst.size - 2, 0))
    if a_dst.size > 1 and shorten == "drop":
        shrink = (a_src[piece + 1] - a_src[piece]) > (a_dst[piece + 1] - a_dst[piece])
        s = np.where(shrink, np.floor(s + 0.5), s)
    return sample_frames(x, s)


def merge_gestures(gestures, blend: int = 7, sigma: float = 0.0, rest_pose=None) -> np.ndarray:
    """List of (T_i, ...) motions -> one (sum T_i, ...) motion (+ blend + 1 frames with a rest pose).

    blend: frames of each following gesture replaced by a linear ramp from the previous gesture's last frame
    (7 at 25 fps in the authors' code). sigma: optional Gaussian smoothing in frames (edges held).
    rest_pose: (...) pose appended through `blend` ramp frames (a robot ends at rest)."""
    parts = [np.asarray(g, dtype=np.float64) for g in gestures if np.asarray(g).shape[0] > 0]
    if not parts:
        raise ValueError("nothing to merge")
    if rest_pose is not None:
        parts.append(np.repeat(np.asarray(rest_pose, dtype=np.float64)[None], blend + 1, axis=0))
    out = [parts[0]]
    for nxt in parts[1:]:
        prev = out[-1][-1]
        nxt = nxt.copy()
        n = min(blend, nxt.shape[0])
        if n > 0:
            end = nxt[n] if n < nxt.shape[0] else nxt[-1]
            w = (np.arange(1, n + 1) / (n + 1)).reshape((-1,) + (1,) * (nxt.ndim - 1))
            nxt[:n] = prev + (end - prev) * w
        out.append(nxt)
    merged = np.concatenate(out, axis=0)
    if sigma > 0:
        merged = gaussian_filter1d(merged, sigma, axis=0, mode="nearest")
    return merged
