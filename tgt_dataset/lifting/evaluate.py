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
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from tgt_dataset.errors import InputError, TgtError
from tgt_dataset.skeletons import CANONICAL

from .cameras import CameraRanges
from .data import (NO_NOISE, OUT_IDX, MotionClip, Noise, backproject_2d, make_views, pool_frames, prepare_clip,
                   read_motion_corpus, upper_body_mode)
from .metrics import mpjpe, p_mpjpe
from .model import Lifter

log = logging.getLogger(__name__)
MOTION_SUFFIXES = (".bvh", ".csv", ".npz")
METHODS = ("lifter", "mean pose", "2D + mean depth", "2D (trunk scale) + mean depth")


# -- inputs -------------------------------------------------------------------------------------------------
def read_kinect_motion(path) -> MotionClip:
    """A Kinect v2 CSV as a canonical clip (untracked joints missing, inferred ones not scored)."""
    from tgt_dataset.ingest.kinect import read_kinect_csv
    from tgt_dataset.skeletons import kinect_to_canonical_axes, to_canonical

    cap = read_kinect_csv(path)
    pos = kinect_to_canonical_axes(cap.positions)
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


def evaluate_lifter(lifter: Lifter, clips: list[MotionClip], ranges: CameraRanges = CameraRanges(),
                    noise: Noise = NO_NOISE, seed: int = 20240, max_poses: int = 20000, max_fps: float = 25.0,
                    upper_body: bool = False) -> EvalResult:
    """Project every pose (thinned to max_fps, at most max_poses) through its own held-out camera (drawn
    from `seed`, not the training seed), lift back and score in mm."""
    poses, measured = pool_frames(clips, max_fps)
    if len(poses) > max_poses:
        keep = np.linspace(0, len(poses) - 1, max_poses).round().astype(int)
        poses, measured = poses[keep], measured[keep]
    views = make_views(poses, measured, np.random.default_rng(seed), ranges, noise)
    uv = views.uv
    if upper_body:
        uv, _ = upper_body_mode(uv, np.zeros(uv.shape[:2]))
    mean = lifter.mean_pose
    preds = {"lifter": lifter.predict(uv),
             "mean pose": np.broadcast_to(mean, views.target.shape).copy(),
             "2D + mean depth": backproject_2d(uv, mean),
             "2D (trunk scale) + mean depth": backproject_2d(uv, mean, "longest")}
    scored = np.zeros(13, dtype=bool)
    scored[OUT_IDX[lifter.trained_outputs]] = True
    mask = views.measured & scored[None]
    joints_seen = mask.any(0)
    if not joints_seen.any():
        raise TgtError("no joint of the evaluation motion can be scored (none measured among the lifter's outputs)")
    names = tuple(n for n, s in zip(CANONICAL.joint_names, joints_seen) if s)
    res = EvalResult(names, {}, {}, {}, {}, poses=len(poses), clips=len(clips))
    for m, pred in preds.items():
        a, per = mpjpe(pred, views.target, mask)
        b, per_p = p_mpjpe(pred, views.target, mask)
        res.mpjpe_mm[m], res.p_mpjpe_mm[m] = 1000 * a, 1000 * b
        res.per_joint_mpjpe_mm[m], res.per_joint_p_mpjpe_mm[m] = 1000 * per[joints_seen], 1000 * per_p[joints_seen]
    return res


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
    return "\n".join(lines)
