"""`tgt build-libraries`: an annotated 3D corpus -> the imagistic, beat and no-gesture libraries.

    <out>/manifest.json            format, fps, skeleton, joints, libraries built with their counts, encoder
    <out>/report.md                what was left out and why, per library
    <out>/<library>/               imagistic | beat | no_gesture, each an artifact (_stage.json) with
        entries.parquet, motion.npz, stats.json, rejects.parquet (+ imagistic: words.parquet, clusters.parquet,
        embeddings.npz)

The whole <out> is written atomically (artifact_writer); each library folder carries its own _stage.json so
it validates on its own (`tgt validate <out>/beat`).
"""

from __future__ import annotations

import logging
from dataclasses import dataclass, replace
from pathlib import Path

from tgt_dataset.artifacts import artifact_writer, check_can_write, write_json
from tgt_dataset.corpus import read_corpus
from tgt_dataset.errors import TgtError
from tgt_dataset.params import Common, build_params
from tgt_dataset.provenance import STAGE_FILE, file_manifest, stage_record
from tgt_dataset.skeletons import CANONICAL

from .beat import BeatParams, build_beat_library
from .heldout import SEGMENTS_FILE, corpus_split_ids, resolve_split, segment_record
from .clips import Limits, extract_clips, screen, select_source
from .imagistic import Embedder, ImagisticParams, TextEmbedder, build_imagistic_library
from .library import FORMAT, MANIFEST, NAMES
from .motion_stats import corpus_motion_stats
from .no_gesture import NoGestureParams, build_no_gesture_library

log = logging.getLogger(__name__)

TYPE_OF = {"imagistic": "Imagistic", "beat": "Beat", "no_gesture": "No-Gesture"}


def build_libraries(corpus, out, libraries=NAMES, *, fps: float = 25.0, stream: str = "3d", source: str = "auto",
                    limits: dict[str, Limits] | None = None, beat: BeatParams = BeatParams(),
                    no_gesture: NoGestureParams = NoGestureParams(),
                    imagistic: ImagisticParams = ImagisticParams(), encoder: str | None = None,
                    embed: Embedder | None = None, device: str = "cpu", encoder_batch: int = 32,
                    config: dict | None = None, overwrite: bool = False, progress: bool = True,
                    split: str = "auto", workers: int = 1, executor: str = "local",
                    ray_address: str | None = None) -> dict:
    """Build the named libraries from a corpus into `out`; returns {library: stats} (see stats.json).

    split: the segments whose gestures are used: auto (train when the corpus has splits, else all) | train |
    val | test | all. The segments used are recorded in <out>/segments.json (heldout.py), so an evaluation can
    refuse libraries that hold one of its segments.

    embed: a `sentence words -> (n, d)` function to use instead of the encoder (the manifest then records
    `encoder` as given, so queries must pass the same function to load_libraries).

    workers / executor / ray_address: how the gestures are cut out of the corpus, one video per task
    (clips.extract_clips: this process, a local pool, or Ray); the libraries are the same either way."""
    libraries = tuple(libraries)
    bad = [n for n in libraries if n not in NAMES]
    if bad or not libraries:
        raise TgtError(f"unknown library {', '.join(bad) or '(none)'}; expected all or one of {', '.join(NAMES)}")
    limits = {n: (limits or {}).get(n, Limits()) for n in libraries}
    check_can_write(out, overwrite, {"corpus": corpus})  # before the clips are cut and embedded, not after
    corp = read_corpus(corpus)
    split = resolve_split(corp, split)
    in_split = set(corpus_split_ids(corp, split))
    gestures = select_source(corp.gestures_df, source)
    gestures = gestures[gestures["segment"].astype(str).isin(in_split)]
    log.info("%s: split %s, %d segments", corp.path, split, len(in_split))
    log.info("%s: %d gestures (source %s) of which %s", corp.path, len(gestures), source,
             ", ".join(f"{(gestures['type'] == TYPE_OF[n]).sum()} {n}" for n in libraries))
    clips, cut_rejects = extract_clips(corp, tuple(TYPE_OF[n] for n in libraries), fps, stream, gestures, progress,
                                       workers=workers, executor=executor, ray_address=ray_address)
    built = {}
    for name in libraries:
        mine = [c for c in clips if c.type == TYPE_OF[name]]
        kept, rejects = screen(mine, limits[name])
        rejects = [r for r in cut_rejects if r["type"] == TYPE_OF[name]] + rejects
        log.info("%s: %d of %d gestures pass screening", name, len(kept), len(mine) + len(
            [r for r in cut_rejects if r["type"] == TYPE_OF[name]]))
        if name == "beat":
            built[name] = build_beat_library(kept, beat, rejects)
        elif name == "no_gesture":
            built[name] = build_no_gesture_library(kept, no_gesture, rejects)
        else:
            if embed is None:
                embed = TextEmbedder(encoder, device, encoder_batch)
            built[name] = build_imagistic_library(kept, embed, imagistic, rejects, progress)
        built[name].stats["limits"] = vars(limits[name])
    inputs = {"corpus": corp.path}
    with artifact_writer(out, "build-libraries", inputs=inputs, config=config, overwrite=overwrite) as w:
        for name, lib in built.items():
            lib.write(w, name)
            sub = w.path / name
            write_json(sub / STAGE_FILE, stage_record(f"build-libraries:{name}", inputs, config or {},
                                                      _counts(lib.stats), file_manifest(sub)))
        manifest = {
            "format": FORMAT, "fps": float(fps), "skeleton": "canonical", "space": "root_rel_m",
            "joints": list(CANONICAL.joint_names), "encoder": encoder, "stream": stream, "source": source,
            "libraries": {n: _counts(b.stats) for n, b in built.items()},
            # the truth statistics `tgt generate` compares its output with (library_build/motion_stats.py)
            "motion_stats": corpus_motion_stats([c.motion for c in clips], fps),
        }
        used = segment_record(corp, gestures["segment"].astype(str).unique(), split)
        w.write_json(SEGMENTS_FILE, used)
        manifest["split"], manifest["segments"] = split, len(used["segments"])
        w.write_json(MANIFEST, manifest)
        (w.file("report.md")).write_text(report(built))
        w.counts.update({f"{n}_entries": b.stats["entries"] for n, b in built.items()})
    return {n: b.stats for n, b in built.items()}


def _counts(stats: dict) -> dict:
    out = {"entries": stats["entries"], "rejected": int(sum(stats["rejects"].values()))}
    if stats["library"] == "imagistic":
        out.update(clusters=stats["clusters"], word_entries=stats["word_entries"])
    return out


def report(built: dict) -> str:
    lines = ["# What the libraries left out", ""]
    for name, lib in built.items():
        s = lib.stats
        lines += [f"## {name}", "", f"{s['entries']} entries kept; {len(lib.rejects)} left out.", ""]
        if len(lib.rejects):
            lines += ["| kind | reason | count | example |", "|---|---|---|---|"]
            for (kind, reason), g in lib.rejects.groupby(["kind", "reason"]):
                ex = g.iloc[0]
                lines.append(f"| {kind} | {reason} | {len(g)} | {ex['id']}: {ex['detail']} |")
            lines.append("")
    return "\n".join(lines) + "\n"


def summary_line(stats: dict) -> str:
    """`imagistic <n> in <k> clusters, beat <n>, no-gesture <n>` (the parts built), then `, purity <p>` when
    the imagistic gestures carry ground-truth concepts."""
    parts = []
    if "imagistic" in stats:
        parts.append(f"imagistic {stats['imagistic']['entries']} in {stats['imagistic']['clusters']} clusters")
    if "beat" in stats:
        parts.append(f"beat {stats['beat']['entries']}")
    if "no_gesture" in stats:
        parts.append(f"no-gesture {stats['no_gesture']['entries']}")
    line = ", ".join(parts)
    agree = stats.get("imagistic", {}).get("agreement")
    if agree:
        line += f", purity {agree['purity']:.3f}"
    return line


# -- CLI -------------------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class LimitOptions:
    """What a library accepts, in seconds (Limits holds frames at the library rate)."""

    min_seconds: float = 0.4
    max_seconds: float = 10.0
    max_missing: float = 0.2  # fraction of frames with an arm or torso joint missing


@dataclass(frozen=True)
class LimitsOptions:
    imagistic: LimitOptions = LimitOptions()
    beat: LimitOptions = LimitOptions()
    no_gesture: LimitOptions = LimitOptions(max_seconds=12.0)


@dataclass(frozen=True, kw_only=True)
class BuildLibrariesOptions(Common):
    """configs/build_libraries.yaml. The energy smoothing is the no-gesture library's and the beats' too; the
    imagistic clustering is seeded by `seed`."""

    corpus: str
    out: str
    preset: str = "default"  # tgt_dataset/presets.py: paper fills imagistic.k (34) when None
    split: str = "auto"
    library: str = "all"
    stream: str = "3d"
    fps: float = 25.0
    source: str = "auto"
    encoder: str | None = None
    encoder_batch: int = 32
    progress: bool = True
    limits: LimitsOptions = LimitsOptions()
    energy: NoGestureParams = NoGestureParams()
    beat: BeatParams = BeatParams()
    imagistic: ImagisticParams = ImagisticParams()
    executor: str = "local"
    ray_address: str | None = None


def limits_at(limits: LimitsOptions, fps: float) -> dict[str, Limits]:
    """Each library's limits in frames at the library rate."""
    out = {}
    for name in NAMES:
        lim = getattr(limits, name)
        out[name] = Limits(min_frames=int(round(lim.min_seconds * fps)), max_frames=int(round(lim.max_seconds * fps)),
                           max_missing_fraction=lim.max_missing)
    return out


def build_libraries_command(cfg: dict) -> None:
    from tgt_dataset.presets import resolve

    cfg = resolve("build-libraries", cfg)  # the preset's imagistic.k where null (recorded)
    o = build_params(BuildLibrariesOptions, cfg, "build-libraries")
    libraries = NAMES if o.library == "all" else tuple(w.strip() for w in o.library.split(","))
    stats = build_libraries(
        Path(o.corpus), Path(o.out), libraries, fps=o.fps, stream=o.stream, source=o.source,
        limits=limits_at(o.limits, o.fps), beat=replace(o.beat, window=o.energy.window, sigma=o.energy.sigma),
        no_gesture=o.energy, imagistic=replace(o.imagistic, seed=o.seed), encoder=o.encoder, device=o.device,
        encoder_batch=o.encoder_batch,
        config={k: v for k, v in cfg.items() if k not in ("executor", "ray_address")},  # how it ran: not recorded
        overwrite=o.overwrite, progress=o.progress, split=o.split or "auto", workers=o.workers or 1,
        executor=o.executor, ray_address=o.ray_address or None)
    print(f"wrote {o.out}")
    print(summary_line(stats))
