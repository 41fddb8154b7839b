"""Lift one clip of detector 2D to 3D: clean the 2D in time, lift frame by frame, repair 3D outliers, and
measure how well the result explains the 2D (weak-perspective reprojection error). Pure array functions."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from tgt_dataset.errors import TgtError
from tgt_dataset.ingest.clean import interpolate_gaps, outlier_mask
from tgt_dataset.skeletons import canonical_map_matrix, get_skeleton, to_canonical

from .data import IN_IDX, J, upper_body_mode
from .model import Lifter
from .rate import same_rate
from .smoothing import apply_filter

LIFTABLE_SKELETONS = ("openpose_body25", "openpose_coco18", "yoon_8", "canonical")
OBSERVED_2D = np.concatenate([IN_IDX, [J("neck")]])  # joints the network sees (spine is derived)
TRUNK_IDX = np.array([J(n) for n in ("spine", "neck", "l_shoulder", "r_shoulder", "l_hip", "r_hip")])


@dataclass(frozen=True)
class LiftParams:
    min_confidence: float = 0.05  # 2D joints at or below this confidence count as missing
    upper_body_threshold: float = 0.5  # mean pelvis/hip confidence below this: legs from the mean pose
    max_gap: int = 12  # frames: longer 2D gaps are not interpolated (the lifter fills them from the mean pose)
    outlier_sigma: float = 2.0  # EW mean +- n sigma (span below) flags an outlier, in 2D and in 3D
    outlier_span: int = 20
    outlier_min_2d: float = 0.25  # ... and the jump must exceed this many neck-to-shoulder lengths
    outlier_min_3d_m: float = 0.06  # ... or this many metres in 3D
    exact_confidence: float = 1.0  # 2D joints at or above this confidence count as exact: never 2D outliers (no
    # confidence given = 1; a detector's stays below 1); above 1 (e.g. 2): test every joint as before issue 27
    smooth_window: int = 5  # Savitzky-Golay window (order 2) of smooth_3d=savgol
    smooth_2d: str = "none"  # filter of the 2D before lifting: none | whittaker | one_euro | savgol
    smooth_2d_lambda: float = 10.0  # Whittaker smoothness of the 2D (frames; larger = smoother)
    smooth_3d: str = "whittaker"  # filter of the lifted 3D: none | whittaker | one_euro | savgol
    smooth_3d_lambda: float = 7.0  # Whittaker smoothness of the 3D, in frames at the lifter's rate (scaled at others)
    smooth_3d_confidence_ref: float = 0.3  # smooth_3d_lambda holds for a clip whose median (1 - confidence) of the
    # seen detector joints is this (the synthetic detector's); a surer clip is smoothed in proportion less, exact 2D
    # (confidence 1) not at all, a less sure one up to 3x more; 0 = smooth_3d_lambda whatever the confidence
    smooth_3d_auto: bool = False  # instead: the 3D smoothness per clip by GCV on the cleaned 2D (rate.gcv_lambda);
    # measured worse on detector 2D (docs/lifting.md, "Frame rate and smoothing")
    smooth_3d_gcv_factor: float = 1.0  # ... the GCV lambda times this
    model_rate: bool = True  # the temporal network sees the 2D resampled to the rate it was trained at ...
    model_rate_tolerance: float = 0.1  # ... unless the clip's rate is within this fraction of it (24 fps, thinned
    # 120-fps mocap, goes in as it is: resampling low-passes the 2D and costs the depth its fast motion)
    repair_depth_only: bool = True  # with xy_from_2d: the 3D outlier repair tests and replaces only the depth of
    # joints seen in 2D (their x, y are the 2D's, already repaired in 2D); false: all of x, y, z (before issue 27)
    smooth_3d_trunk_lambda: float = 0.0  # Whittaker smoothness of the trunk joints (spine, neck, shoulders, hips),
    # whose motion relative to the pelvis is slow in people; 0 = as smooth_3d_lambda
    one_euro_min_cutoff: float = 1.0  # One-Euro: cutoff at rest, Hz ...
    one_euro_beta: float = 0.5  # ... raised by this per (shoulder length or metre) per second of speed
    batch_size: int = 4096

    def __post_init__(self):
        from .smoothing import FILTERS
        for k in ("smooth_2d", "smooth_3d"):
            if getattr(self, k) not in FILTERS:
                raise TgtError(f"lift: {k} must be one of {', '.join(FILTERS)}, got {getattr(self, k)!r}")


@dataclass(frozen=True)
class LiftResult:
    positions: np.ndarray  # (T, 13, 3) root-relative metres, camera-aligned project axes; NaN for lost frames
    filled: np.ndarray  # (T, 13) True where the value rests on no direct 2D observation
    confidence: np.ndarray  # (T, 13) the 2D confidence carried over (0 where filled)
    report: dict


def canonical_2d(positions: np.ndarray, confidence: np.ndarray | None, skeleton: str
                 ) -> tuple[np.ndarray, np.ndarray]:
    """Detector 2D (T, J, 2) of a liftable skeleton -> canonical (T, 13, 2) and confidence (T, 13): a derived
    joint's confidence is the lowest of its sources; joints without a source get 0."""
    if skeleton not in LIFTABLE_SKELETONS:
        raise TgtError(f"cannot lift 2D skeleton {skeleton!r}; expected one of {', '.join(LIFTABLE_SKELETONS)}")
    uv = to_canonical(positions, skeleton) if skeleton != "canonical" else np.asarray(positions, np.float32)
    if confidence is None:
        conf = np.where(np.isnan(uv).any(-1), 0.0, 1.0)
    else:
        m = canonical_map_matrix(get_skeleton(skeleton))
        c = np.where(np.isnan(confidence), 0.0, confidence)
        conf = np.stack([c[:, m[i] > 0].min(axis=1) if (m[i] > 0).any() else np.zeros(len(c))
                         for i in range(len(m))], axis=1)
    return uv, conf.astype(np.float32)


def weak_perspective_error(pose3d: np.ndarray, uv: np.ndarray) -> np.ndarray:
    """Per frame, fit image = s * (x, -y) + t to the observed 2D by least squares and return the mean pixel
    distance over the observed joints (T,), NaN where fewer than 2 joints are observed."""
    p = np.stack([pose3d[..., 0], -pose3d[..., 1]], axis=-1).astype(np.float64)
    q = np.asarray(uv, dtype=np.float64)
    ok = np.isfinite(p).all(-1) & np.isfinite(q).all(-1)
    n = ok.sum(1)
    w = ok / np.maximum(n, 1)[:, None]
    p0, q0 = np.nan_to_num(p), np.nan_to_num(q)
    pm, qm = np.einsum("tj,tjd->td", w, p0), np.einsum("tj,tjd->td", w, q0)
    pc, qc = p0 - pm[:, None], q0 - qm[:, None]
    s = np.einsum("tj,tjd,tjd->t", w, pc, qc) / np.maximum(np.einsum("tj,tjd->t", w, pc ** 2), 1e-12)
    resid = np.linalg.norm(s[:, None, None] * pc - qc, axis=-1)
    err = np.einsum("tj,tj->t", w, resid)
    return np.where(n >= 2, err, np.nan)


def _shoulder_length(uv: np.ndarray) -> float:
    d = np.linalg.norm(uv[:, [J("l_shoulder"), J("r_shoulder")]] - uv[:, [J("neck")]], axis=-1)
    return float(np.nanmedian(d)) if np.isfinite(d).any() else float("nan")


def _predict_at_model_rate(lifter: Lifter, uv: np.ndarray, conf: np.ndarray, fps: float, batch_size: int
                           ) -> np.ndarray:
    """The temporal network at its own rate: the 2D and confidence resampled to lifter.fps, lifted, the 3D
    brought back to `fps` by a cubic spline; with xy_from_2d the x, y of seen joints come from this clip's own
    2D again (not the resampled one)."""
    from .data import keep_2d_xy
    from .rate import from_rate, to_rate

    uv_m = to_rate(uv, fps, lifter.fps)
    conf_m = to_rate(np.where(np.isnan(uv).any(-1), np.nan, conf)[..., None], fps, lifter.fps)[..., 0]
    conf_m = np.where(np.isnan(uv_m).any(-1) | np.isnan(conf_m), 0.0, conf_m)
    pose = from_rate(lifter.predict_sequence(uv_m, conf_m, batch_size), lifter.fps, len(uv), fps)
    if lifter.xy_from_2d:
        n_sh = (~np.isnan(uv[:, [J("l_shoulder"), J("r_shoulder")]]).any(-1)).sum(-1)
        ok = ((~np.isnan(uv[:, J("neck")]).any(-1)) & (n_sh >= 1)) | (n_sh == 2)
        ok &= np.isfinite(pose[:, J("neck")]).all(-1)
        if ok.any():
            untrained = np.isnan(pose).all(0).all(-1)
            pose[ok] = keep_2d_xy(pose[ok], uv[ok], lifter.mean_pose)
            pose[:, untrained] = np.nan
    return pose


def smoothness_3d(params: LiftParams, uv: np.ndarray, rate: float, unit: float, seen_conf: np.ndarray) -> float:
    """The Whittaker lambda of the 3D in this clip's frames. smooth_3d_lambda is given at the lifter's rate and
    scaled by rate^5 (the smoothing spline's penalty for a detector whose error per frame is the same at any
    rate: the third-difference penalty grows as rate^6 against a data term that grows as rate), and by
    the clip's detector uncertainty: median(1 - confidence) of the seen detector joints over
    smooth_3d_confidence_ref, at most 3 (exact 2D, confidence 1: no smoothing). smooth_3d_auto: chosen by GCV
    on the cleaned 2D (in shoulder lengths) instead."""
    from .rate import gcv_lambda

    if params.smooth_3d_auto and params.smooth_3d == "whittaker":
        scale = unit if np.isfinite(unit) and unit > 0 else 1.0
        lam = gcv_lambda(uv[:, OBSERVED_2D] / scale)
        if lam is not None:
            return lam * params.smooth_3d_gcv_factor
    lam = params.smooth_3d_lambda * rate ** 5
    if params.smooth_3d_confidence_ref > 0:
        c = seen_conf[:, OBSERVED_2D]
        c = c[np.isfinite(c)]
        if len(c):
            lam *= min(3.0, float(np.median(1.0 - np.clip(c, 0.0, 1.0))) / params.smooth_3d_confidence_ref)
    return lam


def lift_clip(lifter: Lifter, uv: np.ndarray, confidence: np.ndarray | None, params: LiftParams = LiftParams(),
              fps: float = 25.0) -> LiftResult:
    """Canonical 2D (T, 13, 2) px + confidence (T, 13) -> 3D and a report (filled joints, outliers,
    reprojection error)."""
    uv = np.array(uv, dtype=np.float64, copy=True)
    if uv.ndim != 3 or uv.shape[1:] != (13, 2):
        raise TgtError(f"lift_clip expects canonical 2D (frames, 13, 2), got {uv.shape}")
    t = len(uv)
    conf = np.ones(uv.shape[:2]) if confidence is None else np.asarray(confidence, dtype=np.float64)
    uv[conf <= params.min_confidence] = np.nan
    observed = ~np.isnan(uv).any(-1)
    # spans in frames are frames at the lifter's rate (25 fps): the same time at this clip's rate
    rate = float(fps) / lifter.fps if fps and fps > 0 else 1.0
    span = max(2, int(round(params.outlier_span * rate)))
    max_gap = int(round(params.max_gap * rate))

    # 2D repair: outliers (sudden jumps, e.g. a left/right swap) out, short gaps interpolated.
    unit = _shoulder_length(uv)
    min_dev = params.outlier_min_2d * unit if np.isfinite(unit) else 0.0
    out2d = outlier_mask(uv, params.outlier_sigma, span, min_dev)
    if params.exact_confidence <= 1.0:
        # 2D given as exact (confidence 1: projected motion capture, the `tgt eval lifter` protocol) has no
        # detector glitches; a fast real movement there is not one to cut (the 3D would lose its jerk)
        out2d &= ~(conf >= params.exact_confidence)
    uv[out2d] = np.nan
    seen_conf = np.where(observed & ~out2d, conf, 0.0)
    if params.smooth_2d != "none":
        scale = unit if np.isfinite(unit) and unit > 0 else 1.0
        sm = apply_filter(params.smooth_2d, uv / scale, fps, seen_conf, params.smooth_2d_lambda,
                          params.smooth_window, params.one_euro_min_cutoff, params.one_euro_beta) * scale
        uv = np.where(np.isnan(uv), np.nan, sm)  # filtered where seen; gaps as before
    if lifter.temporal:
        # the temporal network was trained on gappy 2D with a missing mask: no interpolation
        uv_net, upper = upper_body_mode(uv, seen_conf, params.upper_body_threshold)
    else:
        uv_filled, _ = interpolate_gaps(uv, max_gap)
        uv_net, upper = upper_body_mode(uv_filled.astype(np.float64), seen_conf, params.upper_body_threshold)

    # The normaliser needs the neck and one shoulder, or both shoulders (their midpoint stands in for the neck);
    # the temporal model needs that in some frame of the clip and lifts every frame.
    has_neck = ~np.isnan(uv_net[:, J("neck")]).any(-1)
    n_shoulders = (~np.isnan(uv_net[:, [J("l_shoulder"), J("r_shoulder")]]).any(-1)).sum(-1)
    ok = (has_neck & (n_shoulders >= 1)) | (n_shoulders == 2)
    normalisable = ok.copy()  # the frames whose seen joints get x, y from the 2D (xy_from_2d)
    if lifter.temporal and ok.any():
        ok = np.ones(t, bool)
    pose = np.full((t, 13, 3), np.nan)
    if ok.any():
        conf_net = np.where(np.isnan(uv_net).any(-1), 0.0, conf)
        if (lifter.temporal and params.model_rate and t > 1
                and not same_rate(fps, lifter.fps, params.model_rate_tolerance)):
            pose = _predict_at_model_rate(lifter, uv_net, conf_net, float(fps), params.batch_size)
        else:
            pose = lifter.predict_sequence(uv_net, conf_net, params.batch_size)

    # 3D repair: outliers replaced by interpolation, then light smoothing.
    out3d = outlier_mask(pose, params.outlier_sigma, span, params.outlier_min_3d_m)
    xy_seen = np.zeros((t, 13), bool)
    if lifter.xy_from_2d and params.repair_depth_only:
        # x, y of the joints seen in 2D are the 2D's, already cleaned of outliers above: only their depth is
        # tested and repaired, so fast real motion that the 2D shows is not cut as a 3D "jump"
        xy_seen = np.isfinite(uv_net).all(-1) & normalisable[:, None]
        xy_seen[:, [J("pelvis"), J("spine")]] = False
        out_z = outlier_mask(pose[..., 2:], params.outlier_sigma, span, params.outlier_min_3d_m)
        out3d = np.where(xy_seen, out_z, out3d)
    out3d[:, J("pelvis")] = False
    xy_before = pose[..., :2].copy()
    pose[out3d] = np.nan
    pose, _ = interpolate_gaps(pose, max(max_gap, 2))
    pose = pose.astype(np.float64)
    keep = (xy_seen & out3d)[..., None]
    pose[..., :2] = np.where(keep, xy_before, pose[..., :2])
    direct = observed & ~out2d
    if upper:
        direct[:, [J("pelvis"), J("l_hip"), J("r_hip")]] = False
    lam3d = smoothness_3d(params, uv, rate, unit, np.where(observed & ~out2d, conf, np.nan))
    if params.smooth_3d != "none":
        w3 = np.where(direct, np.maximum(conf, 0.1), 0.1)  # joints without a 2D observation count a little
        lost = np.isnan(pose).any(-1)
        raw = pose
        pose = apply_filter(params.smooth_3d, raw, fps, w3, lam3d, params.smooth_window,
                            params.one_euro_min_cutoff, params.one_euro_beta)
        if params.smooth_3d == "whittaker" and params.smooth_3d_trunk_lambda > 0:
            pose[:, TRUNK_IDX] = apply_filter("whittaker", raw[:, TRUNK_IDX], fps, w3[:, TRUNK_IDX],
                                              params.smooth_3d_trunk_lambda * rate ** 5)
        pose[lost] = np.nan  # filters do not invent lost frames
    pose[:, J("pelvis")] = np.where(np.isnan(pose[:, J("pelvis")]), np.nan, 0.0)

    filled = ~direct
    filled[:, J("spine")] = filled[:, J("pelvis")] | filled[:, J("neck")]
    filled |= out3d
    filled[~ok] = True
    reproj = weak_perspective_error(pose[:, OBSERVED_2D], np.where(direct[..., None], uv, np.nan)[:, OBSERVED_2D])
    scored = OBSERVED_2D
    report = {
        "frames": int(t),
        "lost_frames": int((~ok).sum()),
        "upper_body": bool(upper),
        "filled_joints": int(filled[:, scored].sum()),
        "filled_fraction": float(filled[:, scored].mean()) if t else 0.0,
        "outliers_2d": int(out2d.sum()),
        "outliers_3d": int(out3d.sum()),
        "outliers": int(out2d.sum() + out3d.sum()),
        "reprojection_px": float(np.nanmean(reproj)) if np.isfinite(reproj).any() else float("nan"),
        "reprojection_px_p95": float(np.nanpercentile(reproj, 95)) if np.isfinite(reproj).any() else float("nan"),
        "shoulder_px": unit,
        "smooth_3d_lambda": float(lam3d),
    }
    conf_out = np.where(filled, 0.0, conf).astype(np.float32)
    return LiftResult(positions=pose.astype(np.float32), filled=filled, confidence=conf_out, report=report)
