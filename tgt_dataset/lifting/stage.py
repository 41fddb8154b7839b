"""CLI handlers: `tgt train lifter`, `tgt lift`, `tgt eval lifter`. Plain dicts in, typed stage calls, one
summary line out (the last line printed)."""

from __future__ import annotations

import logging
import time
from dataclasses import fields
from pathlib import Path

import numpy as np
import pandas as pd
from tqdm import tqdm

from tgt_dataset.artifacts import artifact_writer, check_can_write
from tgt_dataset.corpus import CorpusData, read_corpus, write_corpus
from tgt_dataset.errors import TgtError
from tgt_dataset.records import PoseSequence

from .augment import Augment
from .cameras import CameraRanges
from .data import NO_NOISE, Noise, complete_canonical, read_motion_corpus, split_clips
from .evaluate import EvalResult, evaluate_lifter, format_table, read_eval_motion
from .export import kinect_csv
from .lift import LiftParams, canonical_2d, lift_clip
from .metrics import p_mpjpe
from .model import Lifter, flops_per_frame, n_parameters
from .train import TrainParams, plot_history, train_lifter

log = logging.getLogger(__name__)
from tgt_dataset.config import check_options  # noqa: E402
INPUT_STREAM_KEPT_AS = "3d_input"  # a 3D stream already in the corpus is kept under this name


def _check_keys(cfg: dict, command: str, keys: set[str]) -> None:
    check_options(cfg, keys, command, require=True)


def set_threads(n) -> None:
    """torch CPU threads (0 keeps torch's default); on a machine shared with other jobs 1 is often faster."""
    n = int(n or 0)
    if n < 0:
        raise TgtError(f"threads must be 0 (default) or positive, got {n}")
    if n:
        import torch
        torch.set_num_threads(n)


def _paths(value) -> list[Path]:
    if value is None or value == "":
        return []
    if isinstance(value, (list, tuple)):
        return [Path(v) for v in value]
    return [Path(p) for p in str(value).split(",") if p]


# -- train lifter -------------------------------------------------------------------------------------------
TRAIN_KEYS = {"data", "out", "stream", "split_by", "val_fraction", "cameras", "noise", "augment", "threads"} | \
    {f.name for f in fields(TrainParams) if f.name not in ("seed", "device")}


def train_params(cfg: dict) -> TrainParams:
    vals = {}
    for f in fields(TrainParams):
        if f.name in ("seed", "device"):
            continue
        default = getattr(TrainParams(), f.name)
        vals[f.name] = bool(cfg[f.name]) if isinstance(default, bool) else type(default)(cfg[f.name])
    return TrainParams(seed=int(cfg["seed"]), device=str(cfg["device"]), **vals)


def run_train_lifter(data: list[Path], out: Path, params: TrainParams, ranges: CameraRanges, noise: Noise,
                     augment: Augment, stream: str = "3d", split_by: str = "speaker", val_fraction: float = 0.2,
                     config: dict | None = None, overwrite: bool = False, progress: bool = True) -> dict:
    """Train a lifter on the 3D streams of corpus artifacts and write it to `out`; returns the history."""
    if not data:
        raise TgtError("train lifter: data= names no corpus (give one or more 3D corpus folders)")
    check_can_write(out, overwrite)
    clips = [c for d in data for c in read_motion_corpus(d, stream, group_by=split_by)]
    train, val = split_clips(clips, val_fraction, params.seed)
    if not val:
        raise TgtError("train lifter: nothing left for validation; add data or lower val_fraction")
    t0 = time.perf_counter()
    lifter, history = train_lifter(train, val, params, ranges, noise, augment, progress=progress)
    history["train_seconds"] = time.perf_counter() - t0
    lifter.extras["data"] = {"corpora": [str(d) for d in data], "stream": stream, "split_by": split_by,
                             "train_groups": sorted({c.group for c in train}),
                             "val_groups": sorted({c.group for c in val})}
    lifter.extras["result"] = {k: history[k] for k in ("best_epoch", "best_val_mpjpe_mm", "stopped_early",
                                                       "train_poses", "val_poses")}
    # Wall-clock times stay out of the artifact: the same data and seed give the same bytes.
    timeless = {k: v for k, v in history.items() if k not in ("seconds", "train_seconds")}
    with artifact_writer(out, "train_lifter", inputs={f"data{i}": d for i, d in enumerate(data)},
                         config=config or {}, overwrite=overwrite) as w:
        lifter.save(w.path)
        plot_history(history, w.file("loss.png"))
        w.write_json("history.json", timeless)
        w.counts.update(parameters=n_parameters(lifter.net), flops_per_frame=flops_per_frame(lifter.net),
                        train_poses=history["train_poses"], val_poses=history["val_poses"],
                        epochs=len(history["epoch"]), best_epoch=history["best_epoch"],
                        best_val_mpjpe_mm=round(history["best_val_mpjpe_mm"], 2))
    history["parameters"] = n_parameters(lifter.net)
    return history


def train_lifter_command(cfg: dict) -> None:
    _check_keys(cfg, "train lifter", TRAIN_KEYS)
    set_threads(cfg["threads"])
    out = Path(cfg["out"])
    h = run_train_lifter(
        data=_paths(cfg["data"]), out=out, params=train_params(cfg),
        ranges=CameraRanges.from_dict(cfg["cameras"]), noise=Noise.from_dict(cfg["noise"]),
        augment=Augment.from_dict(cfg["augment"]), stream=str(cfg["stream"]), split_by=str(cfg["split_by"]),
        val_fraction=float(cfg["val_fraction"]), config=cfg, overwrite=bool(cfg["overwrite"]))
    print(f"trained lifter: {h['parameters']:,} parameters, best val MPJPE {h['best_val_mpjpe_mm']:.1f} mm at "
          f"epoch {h['best_epoch']} of {len(h['epoch'])} ({h['train_seconds']:.0f} s) -> {out}")


# -- lift ---------------------------------------------------------------------------------------------------
LIFT_KEYS = {"corpus", "lifter", "out", "stream", "kinect", "kinect_depth_m", "threads", "xy_from_2d"} | \
    {f.name for f in fields(LiftParams)}


def lift_params(cfg: dict) -> LiftParams:
    return LiftParams(**{f.name: type(getattr(LiftParams(), f.name))(cfg[f.name]) for f in fields(LiftParams)})


def _truth_p_mpjpe_mm(truth: PoseSequence | None, lifted: np.ndarray) -> float:
    """P-MPJPE (mm) against a 3D stream that came with the corpus (e.g. the synthetic ground truth)."""
    if truth is None or truth.dims != 3 or truth.n_frames != len(lifted):
        return float("nan")
    from tgt_dataset.skeletons import to_canonical
    p = truth.positions if truth.skeleton == "canonical" else to_canonical(truth.positions, truth.skeleton)
    gt, measured = complete_canonical(p)
    gt = gt - gt[:, :1]
    val, _ = p_mpjpe(lifted.astype(np.float64), gt, measured)
    return 1000.0 * val


def load_lifter(lifter_dir: Path, device: str = "auto", xy_from_2d: bool | None = None) -> Lifter:
    lifter = Lifter.load(lifter_dir, device)
    if xy_from_2d is not None:
        lifter.xy_from_2d = bool(xy_from_2d)
    return lifter


def run_lift(corpus_dir: Path, lifter_dir: Path, out: Path, params: LiftParams, stream: str = "2d",
             kinect: bool = True, kinect_depth_m: float = 2.5, device: str = "auto", config: dict | None = None,
             overwrite: bool = False, progress: bool = True, xy_from_2d: bool | None = None) -> pd.DataFrame:
    """Lift every segment's 2D stream; write a corpus with "3d" added, report.parquet and Kinect CSVs."""
    check_can_write(out, overwrite)
    corpus = read_corpus(corpus_dir)
    lifter = load_lifter(lifter_dir, device, xy_from_2d)
    data = corpus.load()
    rows = []
    kinect_files: dict[str, str] = {}
    for seg in tqdm(data.segments, desc="lift", unit="segment", disable=not progress):
        streams = data.poses.get(seg.id, {})
        if stream not in streams:
            continue
        seq = streams[stream]
        if seq.dims != 2:
            raise TgtError(f"{corpus.path}: segment {seg.id!r} stream {stream!r} is {seq.dims}D, expected 2D")
        uv, conf = canonical_2d(seq.positions, seq.confidence, seq.skeleton)
        res = lift_clip(lifter, uv, conf, params)
        truth = streams.pop("3d", None)
        if truth is not None:
            streams[INPUT_STREAM_KEPT_AS] = truth
        streams["3d"] = PoseSequence(res.positions, seq.fps, "canonical", "root_rel_m", start=seq.start,
                                     confidence=res.confidence, filled=res.filled)
        rows.append({"segment": seg.id, **res.report, "truth_p_mpjpe_mm": _truth_p_mpjpe_mm(truth, res.positions)})
        if kinect:
            kinect_files[seg.id] = kinect_csv(res.positions, res.filled, seq.fps, kinect_depth_m)
    if not rows:
        raise TgtError(f"{corpus.path}: no segment has a 2D pose stream {stream!r} to lift")
    report = pd.DataFrame(rows)
    with artifact_writer(out, "lift", inputs={"corpus": corpus.path, "lifter": lifter_dir}, config=config or {},
                         overwrite=overwrite) as w:
        write_corpus(w, CorpusData(data.segments, data.poses, data.gestures, data.fps))
        w.write_table("report", report)
        for sid, text in kinect_files.items():
            w.file(f"kinect/{sid}.csv").write_text(text)
        w.counts.update(lifted_segments=len(report), lifted_frames=int(report["frames"].sum()),
                        upper_body_segments=int(report["upper_body"].sum()))
    return report


def lift_command(cfg: dict) -> None:
    _check_keys(cfg, "lift", LIFT_KEYS)
    set_threads(cfg["threads"])
    out = Path(cfg["out"])
    rep = run_lift(Path(cfg["corpus"]), Path(cfg["lifter"]), out, lift_params(cfg), stream=str(cfg["stream"]),
                   kinect=bool(cfg["kinect"]), kinect_depth_m=float(cfg["kinect_depth_m"]),
                   device=str(cfg["device"]), config=cfg, overwrite=bool(cfg["overwrite"]),
                   xy_from_2d=cfg["xy_from_2d"])
    reproj = rep["reprojection_px"].mean()
    print(f"lifted {len(rep)} segments, {int(rep['frames'].sum())} frames ({int(rep['upper_body'].sum())} upper-body), "
          f"{rep['filled_fraction'].mean():.1%} joints filled, reprojection {reproj:.1f} px -> {out}")


# -- eval lifter --------------------------------------------------------------------------------------------
EVAL_KEYS = {"lifter", "input", "stream", "camera_seed", "max_poses", "max_fps", "noisy", "upper_body",
             "cameras", "out", "threads", "xy_from_2d"}


def run_eval_lifter(lifter_dir: Path, inputs: list[Path], stream: str = "3d", camera_seed: int = 20240,
                    max_poses: int = 20000, max_fps: float = 25.0, noisy: bool = False, upper_body: bool = False,
                    cameras: dict | None = None, device: str = "auto", xy_from_2d: bool | None = None
                    ) -> EvalResult:
    """Held-out cameras (same ranges as in training unless `cameras` overrides some) on the given motion."""
    lifter = load_lifter(lifter_dir, device, xy_from_2d)
    trained = lifter.extras.get("train", {})
    ranges = CameraRanges.from_dict({**trained.get("cameras", {}), **(cameras or {})})
    noise = Noise.from_dict(trained.get("noise")) if noisy else NO_NOISE
    clips = [c for p in inputs for c in read_eval_motion(p, stream)]
    return evaluate_lifter(lifter, clips, ranges, noise, seed=camera_seed, max_poses=max_poses, max_fps=max_fps,
                           upper_body=upper_body)


def eval_lifter_command(cfg: dict) -> None:
    _check_keys(cfg, "eval lifter", EVAL_KEYS)
    set_threads(cfg["threads"])
    inputs = _paths(cfg["input"])
    if not inputs:
        raise TgtError("eval lifter: input= names nothing (a corpus folder or a .bvh/.csv/.npz file)")
    res = run_eval_lifter(Path(cfg["lifter"]), inputs, stream=str(cfg["stream"]), camera_seed=int(cfg["camera_seed"]),
                          max_poses=int(cfg["max_poses"]), max_fps=float(cfg["max_fps"]), noisy=bool(cfg["noisy"]),
                          upper_body=bool(cfg["upper_body"]), cameras=cfg["cameras"], device=str(cfg["device"]),
                          xy_from_2d=cfg["xy_from_2d"])
    print(f"{res.poses} poses from {res.clips} clip(s), held-out cameras (seed {cfg['camera_seed']}), "
          f"{'detector-like noisy' if cfg['noisy'] else 'exact'} 2D{', upper-body mode' if cfg['upper_body'] else ''}")
    print(format_table(res))
    if cfg.get("out"):
        out = Path(cfg["out"])
        check_can_write(out, bool(cfg["overwrite"]))
        with artifact_writer(out, "eval_lifter", inputs={"lifter": cfg["lifter"],
                                                          **{f"input{i}": p for i, p in enumerate(inputs)}},
                             config=cfg, overwrite=bool(cfg["overwrite"])) as w:
            w.write_json("metrics.json", {"mpjpe_mm": res.mpjpe_mm, "p_mpjpe_mm": res.p_mpjpe_mm,
                                          "joints": list(res.joints), "poses": res.poses, "clips": res.clips})
            w.write_table("per_joint", pd.DataFrame(
                [{"joint": j, "method": m, "mpjpe_mm": float(res.per_joint_mpjpe_mm[m][i]),
                  "p_mpjpe_mm": float(res.per_joint_p_mpjpe_mm[m][i])}
                 for m in res.mpjpe_mm for i, j in enumerate(res.joints)]))
    print(f"MPJPE {res.mpjpe_mm['lifter']:.1f} P-MPJPE {res.p_mpjpe_mm['lifter']:.1f}")
