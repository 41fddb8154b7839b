"""Cleaning and quality control of pose clips: pure functions on arrays (algorithms.md §1.2, §2).

Positions are (T, J, D) float arrays with NaN where a joint is missing; a joint counts as missing in a frame
when any of its coordinates is NaN. Nothing here reads files or a config: thresholds come in as arguments
(`ClipThresholds`, filled from configs/ingest.yaml by the stage).
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np
from scipy.signal import savgol_filter

from tgt_dataset.errors import TgtError
from tgt_dataset.skeletons import CANONICAL, Skeleton, get_skeleton, to_canonical
from tgt_dataset.timeseries import fill_gaps


def _joint_missing(positions: np.ndarray) -> np.ndarray:
    return np.isnan(positions).any(axis=-1)


def _runs(mask: np.ndarray) -> list[tuple[int, int]]:
    """[start, stop) of each run of True in a 1-D bool array."""
    if not mask.any():
        return []
    d = np.diff(np.concatenate(([0], mask.astype(np.int8), [0])))
    return list(zip(np.flatnonzero(d == 1), np.flatnonzero(d == -1)))


def interpolate_gaps(positions: np.ndarray, max_gap: int) -> tuple[np.ndarray, np.ndarray]:
    """Fill interior gaps of at most `max_gap` frames per joint by linear interpolation in time.

    Gaps at the start or end of the clip (no observation on one side) and longer gaps stay NaN.
    Returns (positions float32, filled) with filled (T, J) True where a value was interpolated."""
    pos = np.asarray(positions, dtype=np.float32)
    return fill_gaps(pos, max_gap, ends="leave", missing=_joint_missing(pos))


def _ewm_side(x: np.ndarray, alpha: float) -> np.ndarray:
    """Exponentially weighted mean of the samples strictly before each frame (NaN skipped), x: (T, K).
    NaN where no earlier sample exists."""
    t, k = x.shape
    mean = np.full((t, k), np.nan)
    m = np.full(k, np.nan)
    for i in range(t):
        mean[i] = m
        xi = x[i]
        ok = ~np.isnan(xi)
        first = ok & np.isnan(m)
        upd = ok & ~first
        m[first] = xi[first]
        m[upd] += alpha * (xi[upd] - m[upd])
    return mean


def _ewm_centred(x: np.ndarray, alpha: float) -> np.ndarray:
    """Average of the forward (frames before) and backward (frames after) EW means, the frame itself
    excluded (one side alone at the ends)."""
    f = _ewm_side(x, alpha)
    b = _ewm_side(x[::-1], alpha)[::-1]
    return np.where(np.isnan(f), b, np.where(np.isnan(b), f, 0.5 * (f + b)))


def outlier_mask(positions: np.ndarray, n_sigma: float = 2.0, span: int = 20,
                 min_deviation: float = 0.0) -> np.ndarray:
    """(T, J) True where a joint jumps: its distance r from its neighbours' mean (the value `replace_outliers`
    would put there) exceeds n_sigma times the EW root-mean-square of r over the surrounding frames (span
    `span`, both sides, the frame itself excluded), and exceeds `min_deviation` (the positions' units).

    The authors test a joint against the EW mean and std of its own positions; on a moving joint that mean
    lags and the std grows with the motion, so only still joints get flagged. Testing the jump from the
    neighbours against the usual size of such jumps keeps their EW statistics, span and 2 sigma, and flags
    glitches on moving joints too. A joint needs both neighbours observed to be tested."""
    pos = np.asarray(positions, dtype=np.float64)
    t, j, d = pos.shape
    if t < 3:
        return np.zeros((t, j), dtype=bool)
    pred = np.full_like(pos, np.nan)
    pred[1:-1] = 0.5 * (pos[:-2] + pos[2:])
    r = np.sqrt(np.sum((pos - pred) ** 2, axis=-1))  # (T, J), NaN where untestable
    var = _ewm_centred(r ** 2, 2.0 / (span + 1.0))
    rz = np.nan_to_num(r, nan=0.0)
    # a spike shows half its jump in each neighbour: only the largest of three adjacent frames is one
    peak = np.ones_like(rz, dtype=bool)
    peak[1:] &= rz[1:] >= rz[:-1]
    peak[:-1] &= rz[:-1] >= rz[1:]
    with np.errstate(invalid="ignore"):
        out = (r > n_sigma * np.sqrt(var)) & (r > min_deviation) & peak
    return out & ~np.isnan(r)


def replace_outliers(positions: np.ndarray, n_sigma: float = 2.0, span: int = 20,
                     min_deviation: float = 0.0) -> np.ndarray:
    """Replace joints that jump (see `outlier_mask`) by the mean of the previous and next frames' values.

    Where a neighbour is an outlier itself the joint becomes NaN (for `interpolate_gaps` to fill)."""
    return _replace(positions, outlier_mask(positions, n_sigma, span, min_deviation))


def _replace(positions: np.ndarray, mask: np.ndarray) -> np.ndarray:
    pos = np.array(positions, dtype=np.float32, copy=True)
    if not mask.any():
        return pos
    usable = np.where(mask[..., None], np.nan, pos)
    prev = np.concatenate([np.full_like(usable[:1], np.nan), usable[:-1]])
    nxt = np.concatenate([usable[1:], np.full_like(usable[:1], np.nan)])
    repl = 0.5 * (prev + nxt)  # NaN unless both neighbours are usable
    pos[mask] = repl[mask]
    return pos


def savgol_smooth(positions: np.ndarray, window: int = 5, order: int = 2) -> np.ndarray:
    """Savitzky-Golay smoothing along time, per joint, over each run of observed frames.

    Runs shorter than the window are left as they are; NaN stays NaN."""
    if window % 2 == 0 or window <= order:
        raise TgtError(f"savgol window must be odd and larger than the order, got window={window} order={order}")
    pos = np.array(positions, dtype=np.float32, copy=True)
    missing = _joint_missing(pos)
    for j in range(pos.shape[1]):
        for a, b in _runs(~missing[:, j]):
            if b - a >= window:
                pos[a:b, j] = savgol_filter(pos[a:b, j].astype(np.float64), window, order, axis=0)
    return pos


def _skeleton(skeleton) -> Skeleton:
    return skeleton if isinstance(skeleton, Skeleton) else get_skeleton(str(skeleton))


def canonical_view(positions: np.ndarray, skeleton) -> np.ndarray:
    """(T, 13, D) canonical joints of any registered skeleton (NaN where a source joint is missing)."""
    return to_canonical(np.asarray(positions, dtype=np.float32), _skeleton(skeleton).name)


def normalise_2d(positions: np.ndarray, skeleton) -> np.ndarray:
    """Neck at the origin in every frame; unit = the clip's median neck-to-shoulder length (mean of both
    sides), so the body's size no longer depends on the camera. Works for any skeleton with a neck and
    shoulders in its canonical map; a clip without a measurable shoulder raises TgtError."""
    pos = np.asarray(positions, dtype=np.float32)
    c = canonical_view(pos, skeleton)
    ci = CANONICAL.index
    neck = c[:, ci("neck")]
    lens = np.stack([np.linalg.norm(c[:, ci(s)] - neck, axis=-1) for s in ("l_shoulder", "r_shoulder")], -1)
    scale = np.nanmedian(np.nanmean(lens, axis=-1)) if np.isfinite(lens).any() else np.nan
    if not np.isfinite(scale) or scale <= 0:
        raise TgtError("normalise_2d: no frame with a neck and a shoulder to measure the shoulder length")
    return ((pos - neck[:, None]) / scale).astype(np.float32)


@dataclass(frozen=True)
class ClipThresholds:
    """The clip filters of Yoon's TED pipeline and its 2D preprocessor (algorithms.md §1.2). A ratio is a
    fraction of frames; pixel sizes are at `reference_height` and scaled to the clip's image height."""

    min_frames: int = 75
    max_mean_people: float = 5.0
    max_back_ratio: float = 0.3  # speaker facing back: right shoulder right of the left one in the image
    max_missing_upper_ratio: float = 0.5  # frames missing any upper joint
    max_sideways_ratio: float = 0.5  # nose outside the shoulders
    min_shoulder_px: float = 100.0
    max_small_ratio: float = 0.5  # frames with the shoulders narrower than min_shoulder_px
    still_max_std_px: float = 1.0  # a still picture: no upper joint moves more than this (std, px)
    max_empty_ratio: float = 0.1  # frames without any joint
    max_missing_ratio: float = 0.5  # missing upper-joint values, all frames together
    reference_height: float = 720.0
    upper_joints: tuple[str, ...] = ("neck", "l_shoulder", "l_elbow", "l_wrist", "r_shoulder", "r_elbow",
                                     "r_wrist")

    def as_dict(self) -> dict:
        return asdict(self)


def _ratio(mask: np.ndarray, valid: np.ndarray) -> float:
    n = int(valid.sum())
    return float((mask & valid).sum() / n) if n else 0.0


def clip_filters(positions: np.ndarray, skeleton, thresholds: ClipThresholds = ClipThresholds(), *,
                 n_people: np.ndarray | None = None, image_height: float | None = None,
                 space: str = "image_px") -> tuple[bool, list[str], dict]:
    """Decide whether a 2D detector clip is usable. Returns (keep, reasons, stats): every failed filter adds
    one reason that states the measured value and the threshold; stats holds all measurements.

    n_people: people detected per frame (OpenPose), for the crowd filter; image_height: pixels (the pixel
    thresholds are given at `thresholds.reference_height`). space: "image_px", or "image_norm" (fractions of
    a frame of unknown size: the pixel-size filters, too small and still picture, cannot be measured; their
    stats are NaN and `size_filters` says why; the other filters are ratios and apply as they are)."""
    if space not in ("image_px", "image_norm"):
        raise TgtError(f"clip_filters expects image_px or image_norm positions, got {space!r}")
    pixels = space == "image_px"
    th = thresholds
    pos = np.asarray(positions, dtype=np.float32)
    if pos.ndim != 3 or pos.shape[-1] != 2:
        raise TgtError(f"clip_filters expects 2D positions (T, J, 2), got {pos.shape}")
    t = pos.shape[0]
    px = (image_height or th.reference_height) / th.reference_height
    c = canonical_view(pos, skeleton)
    ci = CANONICAL.index
    upper = [ci(n) for n in th.upper_joints]
    c_missing = _joint_missing(c)
    empty = _joint_missing(pos).all(axis=1)
    seen = ~empty
    ls, rs, nose = c[:, ci("l_shoulder")], c[:, ci("r_shoulder")], c[:, ci("nose")]
    both = ~(np.isnan(ls).any(-1) | np.isnan(rs).any(-1))
    with np.errstate(invalid="ignore"):
        back = both & (rs[:, 0] > ls[:, 0])
        lo, hi = np.fmin(ls[:, 0], rs[:, 0]), np.fmax(ls[:, 0], rs[:, 0])
        has_nose = both & ~np.isnan(nose).any(-1)
        sideways = has_nose & ((nose[:, 0] < lo) | (nose[:, 0] > hi))
        width = np.linalg.norm(ls - rs, axis=-1)
        small = both & (width < th.min_shoulder_px * px) & pixels
    stds = np.nanstd(c[:, upper], axis=0) if (~c_missing[:, upper]).sum() > 1 else np.zeros((len(upper), 2))
    motion = float(np.nanmax(np.nan_to_num(stds, nan=0.0))) / px if t > 1 else 0.0
    if not pixels:
        motion = float("nan")
    stats = {
        "frames": t,
        "empty_ratio": float(empty.mean()) if t else 1.0,
        "missing_ratio": float(c_missing[:, upper].mean()) if t else 1.0,
        "missing_upper_ratio": _ratio(c_missing[:, upper].any(axis=1), np.ones(t, bool)),
        "back_ratio": _ratio(back, seen),
        "sideways_ratio": _ratio(sideways, seen),
        "small_ratio": _ratio(small, seen) if pixels else float("nan"),
        "shoulder_px_median": float(np.nanmedian(width[both])) if both.any() and pixels else float("nan"),
        "motion_std_px": motion,
        "mean_people": float(np.mean(n_people)) if n_people is not None and len(n_people) else float("nan"),
    }
    if not pixels:
        stats["size_filters"] = "not measured: normalised coordinates (image_norm), frame size unknown"
        stats["shoulder_width_median"] = float(np.nanmedian(width[both])) if both.any() else float("nan")
    reasons = []

    def check(bad: bool, text: str):
        if bad:
            reasons.append(text)

    check(t < th.min_frames, f"too short: {t} frames < {th.min_frames}")
    if n_people is not None and len(n_people):
        check(stats["mean_people"] > th.max_mean_people,
              f"crowd: {stats['mean_people']:.1f} people per frame on average > {th.max_mean_people:g}")
    check(stats["empty_ratio"] > th.max_empty_ratio,
          f"empty frames: {stats['empty_ratio']:.0%} > {th.max_empty_ratio:.0%}")
    check(stats["missing_ratio"] > th.max_missing_ratio,
          f"missing joints: {stats['missing_ratio']:.0%} of upper-joint values > {th.max_missing_ratio:.0%}")
    check(stats["missing_upper_ratio"] > th.max_missing_upper_ratio,
          f"upper body missing: {stats['missing_upper_ratio']:.0%} of frames > {th.max_missing_upper_ratio:.0%}")
    check(stats["back_ratio"] > th.max_back_ratio,
          f"facing back: {stats['back_ratio']:.0%} of frames > {th.max_back_ratio:.0%}")
    check(stats["sideways_ratio"] > th.max_sideways_ratio,
          f"sideways: nose outside the shoulders in {stats['sideways_ratio']:.0%} of frames > "
          f"{th.max_sideways_ratio:.0%}")
    check(pixels and stats["small_ratio"] > th.max_small_ratio,
          f"too small: shoulders under {th.min_shoulder_px * px:.0f} px in {stats['small_ratio']:.0%} of frames > "
          f"{th.max_small_ratio:.0%}")
    check(pixels and seen.any() and t > 1 and motion < th.still_max_std_px,
          f"still picture: upper joints move {motion:.2f} px (std) < {th.still_max_std_px:g}")
    return not reasons, reasons, stats


@dataclass(frozen=True)
class CleanParams:
    """How a kept clip's joints are repaired, in this order: outliers -> gaps -> smoothing."""

    outliers: bool = True
    outlier_sigma: float = 2.0
    outlier_span: int = 20
    outlier_min_px: float = 0.0  # and only when the deviation exceeds this (the positions' unit; ingest's
    # config gives px at 720 p, scaled to each stream by clean_streams)
    max_gap: int = 12
    smooth: bool = True
    smooth_window: int = 5
    smooth_order: int = 2


def clean_positions(positions: np.ndarray, params: CleanParams) -> tuple[np.ndarray, np.ndarray, dict]:
    """Outlier replacement, gap interpolation and smoothing. Returns (positions, filled, stats) where filled
    marks every value that was not observed as is (interpolated or replaced)."""
    pos = np.asarray(positions, dtype=np.float32)
    before = _joint_missing(pos)
    replaced = np.zeros(before.shape, dtype=bool)
    if params.outliers:
        replaced = outlier_mask(pos, params.outlier_sigma, params.outlier_span, params.outlier_min_px)
        pos = _replace(pos, replaced)
    pos, interp = interpolate_gaps(pos, params.max_gap)
    if params.smooth:
        pos = savgol_smooth(pos, params.smooth_window, params.smooth_order)
    filled = (interp | replaced) & ~_joint_missing(pos)
    stats = {"outliers_replaced": int(replaced.sum()), "values_interpolated": int(interp.sum()),
             "missing_before": int(before.sum()), "missing_after": int(_joint_missing(pos).sum())}
    return pos, filled, stats
