"""CLI handlers: `tgt train lifter`, `tgt lift`, `tgt eval lifter`. Plain dicts in, typed stage calls, one
summary line out (the last line printed)."""

from __future__ import annotations

import logging
import time
from contextlib import closing
from dataclasses import dataclass, field, replace
from functools import partial
from pathlib import Path

import numpy as np
import pandas as pd

from tgt_dataset.artifacts import artifact_writer, check_can_write
from tgt_dataset.corpus import check_out_not_in_chain, read_corpus, write_overlay
from tgt_dataset.errors import TgtError
from tgt_dataset.params import Common, build_params, narrow
from tgt_dataset.records import PoseSequence

from .augment import Augment
from .cameras import CameraRanges
from .data import Noise, complete_canonical, read_motion_corpus, split_clips
from .evaluate import EvalResult, evaluate_lifter, format_table, read_eval_motion
from .lift import LiftParams
from .metrics import mean_acceleration, mean_jerk, mpjpe, mpjve, p_mpjpe
from .model import Lifter, flops_per_frame, n_parameters
from .temporal import NO_TEMPORAL_NOISE, TemporalNoise, TemporalParams, train_temporal
from .train import TrainParams, plot_history, train_lifter

log = logging.getLogger(__name__)
from .per_video import INPUT_STREAM_KEPT_AS  # noqa: E402  (a 3D stream already in the corpus)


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
@dataclass(frozen=True, kw_only=True)
class TrainLifterOptions(TrainParams, Common):
    """configs/train_lifter.yaml: the network and optimisation keys are TrainParams' (seed, device: common)."""

    data: tuple[str, ...] | str  # 3D corpus folders or motion files (a list, or comma-separated)
    out: str
    stream: str = "3d"
    split_by: str = "speaker"
    val_fraction: float = 0.2
    preset: str = "default"  # tgt_dataset/presets.py fills the keys left None before the options are built
    model: str | None = None
    residual: bool | None = None
    xy_from_2d: bool | None = None
    temporal: TemporalParams = TemporalParams()
    temporal_noise: TemporalNoise = TemporalNoise()
    cameras: CameraRanges = CameraRanges()
    noise: Noise = Noise()
    augment: Augment = Augment()
    threads: int = 0


def read_training_motion(path: Path, stream: str, split_by: str) -> list:
    """A corpus artifact's 3D stream, or real 3D motion files (a .bvh / Kinect .csv / Human3.6M .npz file or a
    folder of them; each file is its own group for the train/validation split)."""
    p = Path(path)
    if p.is_dir() and (p / "_stage.json").is_file():
        return read_motion_corpus(p, stream, group_by=split_by)
    return read_eval_motion(p, stream)


def run_train_lifter(data: list[Path], out: Path, params: TrainParams, ranges: CameraRanges, noise: Noise,
                     augment: Augment, stream: str = "3d", split_by: str = "speaker", val_fraction: float = 0.2,
                     config: dict | None = None, overwrite: bool = False, progress: bool = True,
                     model: str = "frame", tparams: TemporalParams | None = None,
                     tnoise: TemporalNoise | None = None) -> dict:
    """Train a lifter on the 3D streams of corpus artifacts and/or real 3D motion files and write it to
    `out`; returns the history. model: frame (Martinez et al.) | temporal (dilated temporal convolutions)."""
    if not data:
        raise TgtError("train lifter: data= names no corpus (give one or more 3D corpus folders or mocap files)")
    if model not in ("frame", "temporal"):
        raise TgtError(f"train lifter: model must be frame or temporal, got {model!r}")
    inputs = {f"data{i}": d for i, d in enumerate(data)}
    check_can_write(out, overwrite, inputs)  # before minutes of training, not after
    clips = [c for d in data for c in read_training_motion(d, stream, split_by)]
    train, val = split_clips(clips, val_fraction, params.seed)
    if not val:
        raise TgtError("train lifter: nothing left for validation; add data or lower val_fraction")
    t0 = time.perf_counter()
    if model == "temporal":
        lifter, history = train_temporal(train, val, params, tparams or TemporalParams(), ranges,
                                         tnoise or TemporalNoise(), augment, progress=progress)
    else:
        lifter, history = train_lifter(train, val, params, ranges, noise, augment, progress=progress)
    history["train_seconds"] = time.perf_counter() - t0
    lifter.extras["data"] = {"corpora": [str(d) for d in data], "stream": stream, "split_by": split_by,
                             "train_groups": sorted({c.group for c in train}),
                             "val_groups": sorted({c.group for c in val})}
    lifter.extras["result"] = {k: history[k] for k in ("best_epoch", "best_val_mpjpe_mm", "stopped_early",
                                                       "train_poses", "val_poses")}
    # Wall-clock times stay out of the artifact: the same data and seed give the same bytes.
    timeless = {k: v for k, v in history.items() if k not in ("seconds", "train_seconds")}
    with artifact_writer(out, "train_lifter", inputs=inputs, config=config or {}, overwrite=overwrite) as w:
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
    from tgt_dataset.presets import resolve

    cfg = resolve("train lifter", cfg)  # the preset's model, residual, xy_from_2d where null (recorded)
    o = build_params(TrainLifterOptions, cfg, "train lifter")
    set_threads(o.threads)
    out = Path(o.out)
    h = run_train_lifter(
        data=_paths(o.data), out=out, params=narrow(TrainParams, o), ranges=o.cameras, noise=o.noise,
        augment=o.augment, stream=o.stream, split_by=o.split_by, val_fraction=o.val_fraction, config=cfg,
        overwrite=o.overwrite, model=o.model, tparams=o.temporal, tnoise=o.temporal_noise)
    print(f"model {o.model}" + (f", receptive field {o.temporal.receptive_field} frames"
                                if o.model == "temporal" else ""))
    print(f"trained lifter: {h['parameters']:,} parameters, best val MPJPE {h['best_val_mpjpe_mm']:.1f} mm at "
          f"epoch {h['best_epoch']} of {len(h['epoch'])} ({h['train_seconds']:.0f} s) -> {out}")


# -- lift ---------------------------------------------------------------------------------------------------
@dataclass(frozen=True, kw_only=True)
class LiftOptions(LiftParams, Common):
    """configs/lift.yaml: the 2D cleaning, filter and network keys are LiftParams'."""

    corpus: str
    lifter: str = "auto"
    out: str
    preset: str = "default"  # tgt_dataset/presets.py fills smooth_3d when None
    smooth_3d: str | None = None
    stream: str = "2d"
    kinect: bool = True
    kinect_depth_m: float = 2.5
    truth: str | None = None
    truth_stream: str = "3d"
    xy_from_2d: bool | None = None
    threads: int = 0
    executor: str = "local"
    ray_address: str | None = None
    gpus_per_task: float = 0.0
    resume: bool | str = "auto"
    image_width: float | None = None  # pixels of the source video: normalised 2D is scaled to them (image_size.py)
    image_height: float | None = None

    def __post_init__(self):  # smooth_3d None: the preset's, filled before the options are built (presets.py)
        if self.smooth_3d is not None:
            super().__post_init__()


def align_truth(truth: PoseSequence | None, lifted: PoseSequence) -> tuple[np.ndarray, np.ndarray, slice] | None:
    """The 3D truth (root-relative canonical, hip-centre root as the lifter's) on the lifted frames: (truth
    positions, measured, slice of the lifted frames it covers), matched by start time; None when there is no
    3D truth at the same frame rate."""
    if truth is None or truth.dims != 3 or abs(truth.fps - lifted.fps) > 1e-6:
        return None
    from tgt_dataset.skeletons import to_canonical

    from .data import hip_centre_root
    p = truth.positions if truth.skeleton == "canonical" else to_canonical(truth.positions, truth.skeleton)
    gt, measured = complete_canonical(p)
    gt = hip_centre_root(gt)
    gt = gt - gt[:, :1]
    off = int(round((lifted.start - truth.start) * lifted.fps))  # lifted frame 0 is truth frame `off`
    a0, a1 = max(0, -off), min(lifted.n_frames, truth.n_frames - off)
    if a1 - a0 < 2:
        return None
    return gt[a0 + off:a1 + off], measured[a0 + off:a1 + off], slice(a0, a1)


def truth_scores(truth: PoseSequence | None, lifted: PoseSequence) -> dict:
    """Per-segment comparison with a 3D truth: MPJPE (pelvis-aligned, no other alignment), P-MPJPE, MPJVE
    (mm/frame), mean jerk and acceleration of both (m/s^3, m/s^2, over the joints both have). NaN without
    a truth."""
    keys = ("truth_mpjpe_mm", "truth_p_mpjpe_mm", "truth_mpjve_mm", "truth_frames", "jerk", "jerk_true",
            "jerk_ratio", "accel", "accel_true", "accel_ratio")
    al = align_truth(truth, lifted)
    if al is None:
        return {k: (0 if k == "truth_frames" else float("nan")) for k in keys}
    gt, measured, sl = al
    pred = lifted.positions[sl].astype(np.float64)
    mask = measured & np.isfinite(pred).all(-1)
    both_pred = np.where(mask[..., None], pred, np.nan)
    both_gt = np.where(mask[..., None], gt, np.nan)
    out = {"truth_mpjpe_mm": 1000.0 * mpjpe(pred, gt, mask)[0], "truth_p_mpjpe_mm": 1000.0 * p_mpjpe(pred, gt, mask)[0],
           "truth_mpjve_mm": 1000.0 * mpjve(pred, gt, mask), "truth_frames": int(len(gt))}
    for name, fn in (("jerk", mean_jerk), ("accel", mean_acceleration)):
        a, b = fn(both_pred, lifted.fps), fn(both_gt, lifted.fps)
        out[name], out[f"{name}_true"] = a, b
        out[f"{name}_ratio"] = a / b if b > 0 else float("nan")
    return out


def truth_summary(report: pd.DataFrame) -> str | None:
    """One line: lifted vs true 3D over the segments that have a truth (means over segments; ratios of the
    mean jerk and acceleration)."""
    r = report[report.get("truth_frames", pd.Series(0, index=report.index)) > 0] if len(report) else report
    if not len(r):
        return None
    return (f"lifted vs true 3D ({len(r)} segments): MPJPE {r['truth_mpjpe_mm'].mean():.1f} mm, "
            f"P-MPJPE {r['truth_p_mpjpe_mm'].mean():.1f} mm, MPJVE {r['truth_mpjve_mm'].mean():.2f} mm/frame, "
            f"jerk {r['jerk'].mean():.1f} vs {r['jerk_true'].mean():.1f} m/s^3 "
            f"(ratio {r['jerk'].mean() / r['jerk_true'].mean():.2f}), "
            f"acceleration {r['accel'].mean():.2f} vs {r['accel_true'].mean():.2f} m/s^2 "
            f"(ratio {r['accel'].mean() / r['accel_true'].mean():.2f})")


def print_truth_summary(corpus3d: Path) -> None:
    """The demo's line for a lifted corpus (its report.parquet)."""
    path = Path(corpus3d) / "report.parquet"
    if path.is_file():
        line = truth_summary(pd.read_parquet(path))
        if line:
            print(line)


def load_lifter(lifter_dir: Path, device: str = "auto", xy_from_2d: bool | None = None) -> Lifter:
    lifter = Lifter.load(lifter_dir, device)
    if xy_from_2d is not None:
        lifter.xy_from_2d = bool(xy_from_2d)
    return lifter


def run_lift(corpus_dir: Path, lifter_dir: Path, out: Path, params: LiftParams, stream: str = "2d",
             kinect: bool = True, kinect_depth_m: float = 2.5, device: str = "auto", config: dict | None = None,
             overwrite: bool = False, progress: bool = True, xy_from_2d: bool | None = None,
             truth_dir: Path | None = None, truth_stream: str = "3d", *, workers: int = 1,
             executor: str = "local", ray_address: str | None = None, threads: int = 0,
             gpus_per_task: float = 0.0, resume="auto", image_size: tuple[float, float] | None = None) -> pd.DataFrame:
    """Lift every segment's 2D stream; write an overlay on the corpus that holds only the lifted "3d" stream
    (its input's own "3d" reads as "3d_input"), report.parquet and Kinect CSVs. The report scores each segment
    against its true 3D where there is one: the corpus's own "3d" stream, or
    `truth_dir`'s `truth_stream` for the same segment id (e.g. the synthetic corpus's ground truth).

    The videos are the unit of work (`per_video.lift_video`), mapped by the executor: `executor=local` (this
    process, or a pool of `workers`), or `ray` (docs/executor.md; `ray_address` joins a cluster). The bytes
    written do not depend on the executor or the number of workers. `gpus_per_task` > 0: on a Ray cluster
    with GPUs each task asks for that share of one (and its worker lifts on it); without GPUs, the CPU.
    resume: auto (on with ray) | true | false: finished videos wait in a cache beside `out`
    (`.<out>.partial-<key>/`) that the same command reuses after a crash; removed once `out` is in place."""

    from tgt_dataset.executor import check_executor
    from tgt_dataset.shard_cache import resume_cache
    from tgt_dataset.ingest.stage import resume_enabled

    from .per_video import LiftSettings, cache_dir_for

    check_executor(executor, ray_address)
    use_cache = resume_enabled(resume, executor)
    check_can_write(out, overwrite, {"corpus": corpus_dir, "truth": truth_dir, "lifter": lifter_dir})
    corpus = read_corpus(corpus_dir, check_files=True)  # the overlay's parent: each file checked as it is read
    check_out_not_in_chain(out, corpus)
    truth_corpus = read_corpus(truth_dir) if truth_dir else None
    load_lifter(lifter_dir, "cpu", xy_from_2d)  # a bad lifter folder fails here, before any worker starts
    from .image_size import resolve
    image_size = resolve(corpus, stream, image_size)  # normalised 2D: the frame size to scale it to, or refused
    jobs = lift_jobs(corpus, truth_corpus)
    settings = LiftSettings(corpus=str(corpus.path.resolve()), lifter=str(Path(lifter_dir).resolve()), out_dir="",
                            params=params, stream=stream, kinect=kinect, kinect_depth_m=kinect_depth_m, device=device,
                            xy_from_2d=xy_from_2d,
                            truth=str(truth_corpus.path.resolve()) if truth_corpus is not None else None,
                            truth_stream=truth_stream, threads=threads, image_size=image_size)
    cache = cache_dir_for(out, settings) if use_cache else None
    with resume_cache(cache):
        with artifact_writer(out, "lift", inputs={"corpus": corpus.path, "lifter": lifter_dir,
                                                **({"truth": truth_corpus.path} if truth_corpus is not None else {})},
                             config=config or {}, overwrite=overwrite) as w:
            report = _lift_into(w, corpus, jobs, replace(settings, out_dir=str(w.path)), cache, workers, executor,
                                ray_address, gpus_per_task)
    return report


def _lift_into(w, corpus, jobs, settings, cache, workers, executor, ray_address, gpus_per_task) -> pd.DataFrame:
    """run_lift's body: the videos lifted into the artifact writer `w` (through the cache when there is one),
    then the tables."""
    from tgt_dataset.executor import iter_videos

    from .per_video import cache_entry, lift_video, lift_video_cached, link_entry

    (w.path / "poses").mkdir()
    if settings.kinect:
        (w.path / "kinect").mkdir()
    if cache is not None:
        cache.mkdir(exist_ok=True)
        fn = partial(lift_video_cached, settings=settings, cache_dir=str(cache))
    else:
        fn = partial(lift_video, settings=settings)
    rows, frames = {}, {}
    # closing(): on an error the workers are stopped before the temporary folder is removed
    with closing(iter_videos(fn, jobs, workers, desc="lift", mp_context=_pool_context(settings.device),
                             executor=executor, ray_address=ray_address, count=_lifted_frames,
                             gpus=gpus_per_task)) as it:
        for job, r in zip(jobs, it):
            if cache is not None:
                link_entry(cache_entry(cache, job), w.path)
            rows.update((row["segment"], row) for row in r.rows)
            frames.update(r.frames)
    if not rows:
        raise TgtError(f"{corpus.path}: no segment has a 2D pose stream {settings.stream!r} to lift")
    report = pd.DataFrame([rows[sid] for sid in corpus.segment_ids if sid in rows])
    # the segments, words, gestures and every other stream are read from the input (nothing copied)
    write_overlay(w, corpus, {INPUT_STREAM_KEPT_AS: "3d"})
    w.counts.update(segments=len(corpus), words=int(len(corpus.words_df)),
                    gestures=int(len(corpus.gestures_df)), frames=int(sum(frames.values())))
    w.write_table("report", report)
    w.counts.update(lifted_segments=len(report), lifted_frames=int(report["frames"].sum()),
                    upper_body_segments=int(report["upper_body"].sum()))
    return report


def _pool_context(device: str) -> str | None:
    """fork (the pool starts in a fraction of a second) unless the workers may use CUDA, which a forked
    process cannot initialise: then spawn (each worker imports torch afresh, seconds)."""
    import torch

    return "spawn" if str(device).lower() != "cpu" and torch.version.cuda else None


def _lifted_frames(r) -> int:
    return r.lifted_frames


def lift_jobs(corpus, truth_corpus=None) -> list:
    """One job per video (in the order of the videos' first segments) with its segments that have poses."""
    from .per_video import LiftJob

    truth_ids = set(truth_corpus.segment_ids) if truth_corpus is not None else set()

    def truth_of(sid: str) -> tuple:
        return truth_corpus.pose_sources(sid) if sid in truth_ids else ()

    by_video: dict[str, list] = {}
    for sid, video in zip(corpus.segments_df["id"], corpus.segments_df["video"]):
        sources = corpus.pose_sources(str(sid))
        if sources:
            by_video.setdefault(str(video), []).append((str(sid), sources))
    return [LiftJob(video=v, segments=tuple(segs), truth_sources=tuple(truth_of(s) for s, _ in segs))
            for v, segs in by_video.items()]


def check_paper_lifter(lifter_dir) -> None:
    """preset=paper lifts with a frame-wise lifter (Martinez et al. 2017), as the authors did."""
    from tgt_dataset.input_guard import read_json

    from .model import FRAME

    f = Path(lifter_dir) / "lifter.json"
    model = (read_json(f, what="a lifter description") or {}).get("model", FRAME) if f.is_file() else None
    if model != FRAME:
        raise TgtError(f"lift preset=paper: the lifter {lifter_dir} is {model or 'unknown'!r}, the paper's is frame-wise "
                       f"(Martinez et al. 2017): train one with `tgt train lifter preset=paper` and pass lifter=<it>")


LIFT_RUN_KEYS = ("executor", "ray_address", "workers", "gpus_per_task", "resume")  # how it ran, not what it made


def lift_run_config(cfg: dict) -> dict:
    """The config recorded in `_stage.json`, without the keys that only say how the videos were run (the
    artifact's bytes are the same whichever executor and however many workers made it)."""
    return {k: v for k, v in cfg.items() if k not in LIFT_RUN_KEYS}


def lift_command(cfg: dict) -> None:
    from .image_size import check_option

    from .packaged import describe, resolve_lifter

    from tgt_dataset.presets import resolve

    cfg = resolve("lift", cfg)  # the preset's smooth_3d where null (recorded)
    o = build_params(LiftOptions, cfg, "lift")
    set_threads(o.threads)
    out = Path(o.out)
    lifter_dir, kind = resolve_lifter(o.lifter, o.work)  # auto: the workspace's lifter, else the packaged one
    print(describe(lifter_dir, kind))
    if o.preset == "paper":
        check_paper_lifter(lifter_dir)
    rep = run_lift(Path(o.corpus), lifter_dir, out, narrow(LiftParams, o), stream=o.stream, kinect=o.kinect,
                   kinect_depth_m=o.kinect_depth_m, device=o.device, config=lift_run_config(cfg),
                   overwrite=o.overwrite, xy_from_2d=o.xy_from_2d, truth_dir=Path(o.truth) if o.truth else None,
                   truth_stream=o.truth_stream, workers=o.workers or 1, executor=o.executor,
                   ray_address=o.ray_address or None, threads=o.threads, gpus_per_task=o.gpus_per_task,
                   resume=o.resume, image_size=check_option(o.image_width, o.image_height))
    reproj = rep["reprojection_px"].mean()
    line = truth_summary(rep)
    if line:
        print(line)
    print(f"lifted {len(rep)} segments, {int(rep['frames'].sum())} frames ({int(rep['upper_body'].sum())} upper-body), "
          f"{rep['filled_fraction'].mean():.1%} joints filled, reprojection {reproj:.1f} px -> {out}")


# -- eval lifter --------------------------------------------------------------------------------------------
@dataclass(frozen=True, kw_only=True)
class EvalLifterOptions(Common):
    """configs/eval_lifter.yaml."""

    lifter: str = "auto"
    input: tuple[str, ...] | str  # a corpus or 3D file, or several (a list, or comma-separated)
    stream: str = "3d"
    camera_seed: int = 20240
    cameras: dict = field(default_factory=dict)  # overrides of the lifter's training camera ranges
    max_poses: int = 20000
    max_fps: float = 25.0
    noisy: bool = False
    chain: bool = True
    lift: LiftParams = LiftParams()
    chunk_frames: int = 250
    upper_body: bool = False
    out: str | None = None
    xy_from_2d: bool | None = None
    threads: int = 0


def run_eval_lifter(lifter_dir: Path, inputs: list[Path], stream: str = "3d", camera_seed: int = 20240,
                    max_poses: int = 20000, max_fps: float = 25.0, noisy: bool = False, upper_body: bool = False,
                    cameras: dict | None = None, device: str = "auto", xy_from_2d: bool | None = None,
                    chain: bool = True, lift: LiftParams = LiftParams(), chunk_frames: int = 250) -> EvalResult:
    """Held-out cameras (same ranges as in training unless `cameras` overrides some) on the given motion;
    noisy: the temporal detector noise (the lifter's own training noise if it is temporal, else the default),
    for both models alike."""
    clips = [c for p in inputs for c in read_eval_motion(p, stream)]
    return run_eval_lifter_clips(lifter_dir, clips, camera_seed=camera_seed, max_poses=max_poses, max_fps=max_fps,
                                 noisy=noisy, upper_body=upper_body, cameras=cameras, device=device,
                                 xy_from_2d=xy_from_2d, chain=chain, lift=lift, chunk_frames=chunk_frames)


def run_eval_lifter_clips(lifter_dir: Path, clips: list, camera_seed: int = 20240, max_poses: int = 20000,
                          max_fps: float = 25.0, noisy: bool = False, upper_body: bool = False,
                          cameras: dict | None = None, device: str = "auto", xy_from_2d: bool | None = None,
                          chain: bool = True, lift: LiftParams = LiftParams(), chunk_frames: int = 250
                          ) -> EvalResult:
    """run_eval_lifter on motion clips already read (lifting/rate.py resamples them first)."""
    lifter = load_lifter(lifter_dir, device, xy_from_2d)
    trained = lifter.extras.get("train", {})
    ranges = build_params(CameraRanges, {**trained.get("cameras", {}), **(cameras or {})}, "eval lifter cameras")
    noise = build_params(TemporalNoise, trained.get("temporal_noise"), "eval lifter") if noisy else NO_TEMPORAL_NOISE
    return evaluate_lifter(lifter, clips, ranges, noise, seed=camera_seed, max_poses=max_poses, max_fps=max_fps,
                           upper_body=upper_body, lift_params=lift if chain else None,
                           chunk_frames=chunk_frames)


def eval_lifter_command(cfg: dict) -> None:
    from .packaged import describe, resolve_lifter, weights_sha256

    o = build_params(EvalLifterOptions, cfg, "eval lifter")
    set_threads(o.threads)
    inputs = _paths(o.input)
    if not inputs:
        raise TgtError("eval lifter: input= names nothing (a corpus folder or a .bvh/.csv/.npz file)")
    lifter_dir, kind = resolve_lifter(o.lifter, o.work)  # auto: the workspace's lifter, else the packaged one
    print(describe(lifter_dir, kind))
    read = {"lifter": lifter_dir, **{f"input{i}": p for i, p in enumerate(inputs)}}
    if o.out:
        check_can_write(o.out, o.overwrite, read)  # before the evaluation, not after
    res = run_eval_lifter(lifter_dir, inputs, stream=o.stream, camera_seed=o.camera_seed, max_poses=o.max_poses,
                          max_fps=o.max_fps, noisy=o.noisy, upper_body=o.upper_body, cameras=o.cameras,
                          device=o.device, xy_from_2d=o.xy_from_2d, chain=o.chain, lift=o.lift,
                          chunk_frames=o.chunk_frames)
    print(f"{res.poses} poses from {res.clips} clip(s), held-out cameras (seed {o.camera_seed}), "
          f"{'detector-like noisy' if o.noisy else 'exact'} 2D{', upper-body mode' if o.upper_body else ''}, "
          f"{'the tgt lift chain (filters, repair)' if o.chain else 'the network alone'}")
    print(format_table(res))
    if o.out:
        out = Path(o.out)
        with artifact_writer(out, "eval_lifter", inputs=read, config=cfg, overwrite=o.overwrite) as w:
            w.write_json("metrics.json", {"mpjpe_mm": res.mpjpe_mm, "p_mpjpe_mm": res.p_mpjpe_mm,
                                          "mpjve_mm": res.mpjve_mm, "jerk_ratio": res.jerk_ratio,
                                          "accel_ratio": res.accel_ratio, "true_jerk": res.true_jerk,
                                          "true_accel": res.true_accel,
                                          "joints": list(res.joints), "poses": res.poses, "clips": res.clips,
                                          "fps": res.fps, "lifter": kind,
                                          "lifter_sha256": weights_sha256(lifter_dir)})
            w.write_table("per_joint", pd.DataFrame(
                [{"joint": j, "method": m, "mpjpe_mm": float(res.per_joint_mpjpe_mm[m][i]),
                  "p_mpjpe_mm": float(res.per_joint_p_mpjpe_mm[m][i])}
                 for m in res.mpjpe_mm for i, j in enumerate(res.joints)]))
    print(f"MPJVE {res.mpjve_mm['lifter']:.2f} mm/frame, jerk ratio {res.jerk_ratio['lifter']:.2f}, "
          f"acceleration ratio {res.accel_ratio['lifter']:.2f} (lifted / true)")
    print(f"MPJPE {res.mpjpe_mm['lifter']:.1f} P-MPJPE {res.p_mpjpe_mm['lifter']:.1f}")
