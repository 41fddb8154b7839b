"""Evaluate a lifter on 3D motion: project through held-out virtual cameras, lift back, score MPJPE and
P-MPJPE per joint next to two references computed on the same views:
- `mean pose`: the training mean pose for every frame;
- `2D + mean depth`: x, y from the 2D (neck-centred, scaled by the mean pose's neck-to-shoulder length),
  z from the mean pose (the answer of a lifter that learnt nothing about depth);
- `2D (trunk scale) + mean depth`: the same with the lifter's own metric scale (`metres_per_unit`
  "longest": the larger of the shoulder and trunk length ratios), which the lifter with `xy_from_2d` uses
  for its x, y: the lifter's margin over this one is its depth alone.
"""

from __future__ import annotations

import logging
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from tgt_dataset.errors import InputError, TgtError
from tgt_dataset.skeletons import CANONICAL

from .cameras import CameraRanges
from .data import OUT_IDX, J, MotionClip, backproject_2d, prepare_clip, read_motion_corpus, upper_body_mode
from .lift import LiftParams, lift_clip
from .metrics import derivative_norm, mpjpe, mpjve, p_mpjpe
from .model import Lifter
from .temporal import NO_TEMPORAL_NOISE, TemporalNoise, project_windows, temporal_detector_2d

log = logging.getLogger(__name__)
MOTION_SUFFIXES = (".bvh", ".csv", ".npz")
METHODS = ("lifter", "mean pose", "2D + mean depth", "2D (trunk scale) + mean depth")


# -- inputs -------------------------------------------------------------------------------------------------
def read_kinect_motion(path) -> MotionClip:
    """A Kinect v2 CSV as a canonical clip (untracked joints missing, inferred ones not scored)."""
    from tgt_dataset.ingest.kinect import read_kinect_csv
    from tgt_dataset.skeletons import flip_kinect_axes, to_canonical

    cap = read_kinect_csv(path)
    pos = flip_kinect_axes(cap.positions)
    pos[cap.states == 0] = np.nan
    dt = np.diff(cap.timestamps_ms)
    fps = 1000.0 / float(np.median(dt)) if len(dt) and np.median(dt) > 0 else 30.0
    tracked = np.where((cap.states == 2)[..., None], 1.0, np.nan).repeat(3, axis=-1)
    scored = ~np.isnan(to_canonical(tracked, "kinect_v2")).any(-1)
    return prepare_clip(Path(path).stem, Path(path).name, to_canonical(pos, "kinect_v2"), fps, scored=scored)


def read_eval_motion(path, stream: str = "3d") -> list[MotionClip]:
    """A corpus artifact (its 3D stream), one 3D file chosen by suffix (.bvh, .csv for Kinect v2, .npz for
    Human3.6M format), or a plain folder of such files (every one under it, in name order)."""
    p = Path(path)
    if p.is_dir() and (p / "_stage.json").is_file():
        return read_motion_corpus(p, stream, group_by="segment")
    if p.is_dir():
        files = sorted(f for f in p.rglob("*") if f.is_file() and f.suffix.lower() in MOTION_SUFFIXES)
        if not files:
            raise InputError(p, "neither a corpus artifact (no _stage.json) nor a folder with .bvh, .csv (Kinect "
                                "v2) or .npz (Human3.6M) files")
        return [c for f in files for c in read_eval_motion(f, stream)]
    if not p.is_file():
        raise InputError(p, "no such file or corpus folder")
    suffix = p.suffix.lower()
    if suffix == ".csv":
        return [read_kinect_motion(p)]
    if suffix in (".bvh", ".npz"):
        return _read_with_ingest(p, "bvh" if suffix == ".bvh" else "h36m", stream)
    raise InputError(p, f"unknown 3D input {suffix!r}; expected a corpus folder, .bvh, .csv (Kinect v2) or .npz "
                        "(Human3.6M)")


def _read_with_ingest(p: Path, source: str, stream: str) -> list[MotionClip]:
    """BVH and Human3.6M files through the ingest adapters (they own those formats)."""
    from tgt_dataset.ingest.common import IngestParams
    from tgt_dataset.ingest.sources import adapter

    mod = adapter(source)
    params = IngestParams(source=source)
    clips = []
    for job in mod.list_jobs(p, params):
        for c in mod.load_clips(job, params):
            if stream not in c.streams:
                raise InputError(p, f"the {source} adapter gave no {stream!r} stream (streams: {sorted(c.streams)})")
            seq = c.streams[stream]
            clip = prepare_clip(c.segment.id, f"{p.name}/{c.segment.speaker}", seq.positions, seq.fps,
                                seq.skeleton, seq.space)
            if len(clip.positions):
                clips.append(clip)
    if not clips:
        raise InputError(p, "no frame with a pelvis, neck and shoulders to evaluate on")
    return clips


# -- evaluation ---------------------------------------------------------------------------------------------
@dataclass
class EvalResult:
    joints: tuple[str, ...]  # the scored joints
    mpjpe_mm: dict[str, float]  # method -> mean
    p_mpjpe_mm: dict[str, float]
    per_joint_mpjpe_mm: dict[str, np.ndarray]  # method -> (len(joints),)
    per_joint_p_mpjpe_mm: dict[str, np.ndarray]
    poses: int
    clips: int
    mpjve_mm: dict[str, float] = field(default_factory=dict)  # method -> mm/frame
    jerk_ratio: dict[str, float] = field(default_factory=dict)  # method -> mean jerk / true mean jerk
    accel_ratio: dict[str, float] = field(default_factory=dict)
    true_jerk: float = float("nan")  # m/s^3 of the evaluated motion
    true_accel: float = float("nan")
    fps: float = 25.0
    chunks: int = 0


def eval_sequences(clips: list[MotionClip], max_fps: float, max_poses: int, chunk_frames: int
                   ) -> list[tuple[np.ndarray, np.ndarray, float]]:
    """Clips thinned to about max_fps, cut into pieces of at most chunk_frames (each will get its own
    camera), evenly chosen so that at most max_poses frames remain."""
    pieces = []
    for c in clips:
        step = max(1, int(round(c.fps / max_fps))) if max_fps else 1
        p, m = c.positions[::step], c.measured[::step]
        n = max(1, int(np.ceil(len(p) / chunk_frames)))
        for k in range(n):
            sl = slice(k * len(p) // n, (k + 1) * len(p) // n)
            if sl.stop > sl.start:  # single poses too (per-frame scores only)
                pieces.append((p[sl].astype(np.float64), m[sl], c.fps / step))
    if not pieces:
        raise TgtError("no frames to evaluate on")
    total = sum(len(x[0]) for x in pieces)
    if total > max_poses:
        keep_n = max(1, int(len(pieces) * max_poses / total))
        idx = np.linspace(0, len(pieces) - 1, keep_n).round().astype(int)
        pieces = [pieces[i] for i in sorted(set(idx.tolist()))]
    return pieces


def evaluate_lifter(lifter: Lifter, clips: list[MotionClip], ranges: CameraRanges = CameraRanges(),
                    noise: TemporalNoise = NO_TEMPORAL_NOISE, seed: int = 20240, max_poses: int = 20000,
                    max_fps: float = 25.0, upper_body: bool = False, lift_params: LiftParams | None = None,
                    chunk_frames: int = 250) -> EvalResult:
    """Cut the motion (thinned to max_fps, at most max_poses frames) into pieces of up to chunk_frames, see
    each through its own held-out camera (drawn from `seed`, not the training seed) with `noise` (exact by
    default; confidence 1), lift back and score in mm: per frame (MPJPE, P-MPJPE) and in time (MPJVE, the
    ratio of mean jerk and acceleration to the truth's). `lift_params` given: the whole `tgt lift` chain
    (2D cleaning, filters, 3D repair); None: the network alone."""
    pieces = eval_sequences(clips, max_fps, max_poses, chunk_frames)
    rng = np.random.default_rng(seed)
    mean = lifter.mean_pose
    preds = {m: [] for m in METHODS}
    targets, masks, fpss = [], [], []
    for p, m, fps in pieces:
        uv, target = project_windows(p[None], rng, ranges)
        uv, conf = temporal_detector_2d(uv, p[None], fps, rng, noise)
        uv, conf, target = uv[0].astype(np.float64), conf[0], target[0]
        if upper_body:
            uv, _ = upper_body_mode(uv, np.zeros(uv.shape[:2]))
            conf = np.where(np.isnan(uv).any(-1), 0.0, conf)
        if lift_params is not None:
            pose = lift_clip(lifter, uv, conf, lift_params, fps=fps).positions.astype(np.float64)
        else:
            pose = lifter.predict_sequence(uv, conf)
        preds["lifter"].append(pose)
        preds["mean pose"].append(np.broadcast_to(mean, target.shape).copy())
        refs = {"2D + mean depth": "shoulders", "2D (trunk scale) + mean depth": "longest"}
        for name, scale in refs.items():
            out = np.full(target.shape, np.nan)
            ok = _normalisable(uv)
            if ok.any():
                out[ok] = backproject_2d(uv[ok], mean, scale)
            preds[name].append(out)
        targets.append(target)
        masks.append(m)
        fpss.append(fps)
    scored = np.zeros(13, dtype=bool)
    scored[OUT_IDX[lifter.trained_outputs]] = True
    target_all = np.concatenate(targets)
    mask_all = np.concatenate(masks) & scored[None]
    joints_seen = mask_all.any(0)
    if not joints_seen.any():
        raise TgtError("no joint of the evaluation motion can be scored (none measured among the lifter's outputs)")
    names = tuple(n for n, s in zip(CANONICAL.joint_names, joints_seen) if s)
    res = EvalResult(names, {}, {}, {}, {}, poses=len(target_all), clips=len(clips),
                     fps=float(np.median(fpss)), chunks=len(pieces))
    true_j, true_a = _motion(targets, [mk & scored[None] for mk in masks], fpss)
    res.true_jerk, res.true_accel = true_j, true_a
    for meth, plist in preds.items():
        pred = np.concatenate(plist)
        a, per = mpjpe(pred, target_all, mask_all)
        b, per_p = p_mpjpe(pred, target_all, mask_all)
        res.mpjpe_mm[meth], res.p_mpjpe_mm[meth] = 1000 * a, 1000 * b
        res.per_joint_mpjpe_mm[meth], res.per_joint_p_mpjpe_mm[meth] = 1000 * per[joints_seen], 1000 * per_p[joints_seen]
        v = [(mpjve(pp, tt, mk & scored[None]), len(tt)) for pp, tt, mk in zip(plist, targets, masks)]
        v = [(x, n) for x, n in v if np.isfinite(x)]
        res.mpjve_mm[meth] = 1000 * float(np.average([x for x, _ in v], weights=[n for _, n in v])) if v else float("nan")
        pj, pa = _motion([np.where((mk & scored[None])[..., None], pp, np.nan) for pp, mk in zip(plist, masks)],
                         [mk & scored[None] for mk in masks], fpss)
        res.jerk_ratio[meth] = pj / true_j if true_j > 0 else float("nan")
        res.accel_ratio[meth] = pa / true_a if true_a > 0 else float("nan")
    return res


def _normalisable(uv: np.ndarray) -> np.ndarray:
    n_sh = (~np.isnan(uv[:, [J("l_shoulder"), J("r_shoulder")]]).any(-1)).sum(-1)
    return ((~np.isnan(uv[:, J("neck")]).any(-1)) & (n_sh >= 1)) | (n_sh == 2)


def _motion(seqs, masks, fpss) -> tuple[float, float]:
    """Mean jerk and acceleration (m/s^3, m/s^2) over all pieces, scored joints only."""
    out = []
    for order in (3, 2):
        s = n = 0.0
        for x, mk, fps in zip(seqs, masks, fpss):
            a, k = derivative_norm(np.where(mk[..., None], x, np.nan), fps, order)
            s, n = s + a, n + k
        out.append(s / n if n else float("nan"))
    return out[0], out[1]


def format_table(res: EvalResult) -> str:
    """Per-joint MPJPE / P-MPJPE (mm) of the lifter and both references, then the means."""
    w = {m: len(m) + 8 for m in METHODS}  # "<method> MPJPE" right-aligned, then P-MPJPE
    head = f"{'joint':<12}" + "".join(f"{m + ' MPJPE':>{w[m]}}{'P-MPJPE':>9}" for m in METHODS)
    lines = [head, "-" * len(head)]
    for i, n in enumerate(res.joints):
        lines.append(f"{n:<12}" + "".join(f"{res.per_joint_mpjpe_mm[m][i]:>{w[m]}.1f}"
                                          f"{res.per_joint_p_mpjpe_mm[m][i]:>9.1f}" for m in METHODS))
    lines.append("-" * len(head))
    lines.append(f"{'mean':<12}" + "".join(f"{res.mpjpe_mm[m]:>{w[m]}.1f}{res.p_mpjpe_mm[m]:>9.1f}" for m in METHODS))
    if res.mpjve_mm:
        lines.append(f"{'MPJVE mm/f':<12}" + "".join(f"{res.mpjve_mm[m]:>{w[m]}.2f}{'':>9}" for m in METHODS))
        lines.append(f"{'jerk ratio':<12}" + "".join(f"{res.jerk_ratio[m]:>{w[m]}.2f}{'':>9}" for m in METHODS))
        lines.append(f"{'accel ratio':<12}" + "".join(f"{res.accel_ratio[m]:>{w[m]}.2f}{'':>9}" for m in METHODS))
        lines.append(f"(motion at {res.fps:.0f} fps in {res.chunks} pieces, one camera each: true mean jerk "
                     f"{res.true_jerk:.1f} m/s^3, acceleration {res.true_accel:.2f} m/s^2)")
    return "\n".join(lines)
