"""What `tgt annotate export | import | aggregate` take when not told: the workspace's own artifacts, not the
demo's synthetic corpus, and the audio that ingest copied into the corpus.

- corpus=auto (export, aggregate): for aggregate, the corpus the workspace's batch was exported from (its
  `_stage.json`); else the workspace's lifted corpus (`corpus3d`), else its ingested corpus (`corpus`), else the
  synthetic corpus of `tgt synth` (`synth/corpus`). The log says which was taken and why.
- results=auto (import): the MTurk results CSV in the workspace's batch folder (`mturk_batch/`, where a user
  puts the file MTurk gives, `Batch_<id>_batch_results.csv`); without a batch, the synth's simulated results.
- audio (export): each video's audio as the corpus records it (`audio.parquet`, through an overlay's parents;
  a synthetic corpus's from its synth folder's `audio/`); a video without one is a WARNING (workers would
  label co-speech gestures on a silent clip), `audio=false` leaves the audio out on purpose.
"""

from __future__ import annotations

import logging
from pathlib import Path

from tgt_dataset.corpus_audio import corpus_audio
from tgt_dataset.corpus_audio import stage_of as _stage
from tgt_dataset.errors import TgtError
from tgt_dataset.workspace import work_path

log = logging.getLogger(__name__)

AUTO = "auto"
# (workspace kind, what it is), in the order a default corpus is looked for
CORPUS_ORDER = (("lifted", "the lifted corpus (tgt lift)"), ("corpus", "the ingested corpus (tgt ingest)"),
                ("synth", "the synthetic corpus (tgt synth)"))


def _is_corpus(folder: Path) -> bool:
    return folder.is_dir() and _stage(folder) is not None and \
        ((folder / "segments.parquet").is_file() or (folder / "parent.json").is_file())


def workspace_corpus(work, command: str) -> tuple[Path, str]:
    """(corpus folder, what it is) of the workspace, in CORPUS_ORDER; refused when it holds none."""
    for kind, what in CORPUS_ORDER:
        folder = work_path(work, kind) / ("corpus" if kind == "synth" else "")
        if _is_corpus(folder):
            return folder, what
    tried = ", ".join(str(work_path(work, k)) + ("/corpus" if k == "synth" else "") for k, _ in CORPUS_ORDER)
    raise TgtError(f"{command}: corpus=auto found no corpus in the workspace {work} (looked for {tried}); run "
                   "`tgt ingest` (and `tgt lift`) with this work=, or pass corpus=<dir>")


def batch_corpus(work) -> Path | None:
    """The corpus the workspace's batch (`tgt annotate export`) was exported from, when it is still there."""
    rec = _stage(work_path(work, "batch"))
    path = ((rec or {}).get("inputs") or {}).get("corpus", {}) if rec and rec.get("stage") == "annotate_export" else {}
    p = Path(path["path"]) if isinstance(path, dict) and isinstance(path.get("path"), str) else None
    return p if p is not None and _is_corpus(p) else None


def resolve_corpus(value, work, command: str, *, from_batch: bool = False) -> Path:
    """corpus= as given, or (auto) the workspace's, logged."""
    if str(value) != AUTO:
        return Path(value)
    if from_batch and (p := batch_corpus(work)) is not None:
        log.info("%s: corpus=auto: %s, the corpus the workspace's batch %s was exported from", command, p,
                 work_path(work, "batch"))
        return p
    p, what = workspace_corpus(work, command)
    log.info("%s: corpus=auto: %s, %s of the workspace", command, p, what)
    return p


def resolve_results(value, work) -> Path:
    """results= as given, or (auto) the results CSV in the workspace's batch folder, else the synth's."""
    if str(value) != AUTO:
        return Path(value)
    batch = work_path(work, "batch")
    if batch.is_dir():
        found = sorted(p for p in batch.glob("*.csv") if "results" in p.name.lower())
        if len(found) == 1:
            log.info("annotate import: results=auto: %s, in the workspace's batch folder", found[0])
            return found[0]
        if found:
            raise TgtError(f"annotate import: results=auto: {batch} holds {len(found)} results files "
                           f"({', '.join(p.name for p in found[:3])}); pass results=<csv>")
        raise TgtError(f"annotate import: results=auto: no MTurk results CSV in the workspace's batch {batch}: "
                       "download the batch's results from MTurk (Batch_<id>_batch_results.csv) into it, or pass "
                       "results=<csv>")
    synth = work_path(work, "synth") / "mturk" / "batch_results.csv"
    if synth.is_file():
        log.info("annotate import: results=auto: %s, the synthetic corpus's simulated crowd (no batch in the "
                 "workspace)", synth)
        return synth
    raise TgtError(f"annotate import: results=auto found no results in the workspace {work} (no batch "
                   f"{batch}, no {synth}); pass results=<MTurk results CSV>")


def folder_audio(folder: Path, videos) -> dict[str, Path]:
    """video id -> `<folder>/<video>.wav|.flac` where there is one."""
    from .hit import find_media

    return {v: p for v in videos if (p := find_media(folder, v, (".wav", ".flac"))) is not None}


def export_audio(corpus, videos: list[str], audio: bool, audio_dir: Path | None) -> dict[str, Path]:
    """The audio each exported video's clips get: audio_dir's when given, else the corpus's; each video without
    one a WARNING (none with audio=false, which is said at INFO)."""
    if not audio:
        log.info("annotate export: audio=false: the clips have no audio, on purpose")
        return {}
    if audio_dir is not None:
        if not audio_dir.is_dir():
            raise TgtError(f"annotate export: audio_dir={audio_dir} is not a folder; pass a folder of "
                           "<video>.wav|.flac, leave it out to use the corpus's audio, or audio=false")
        found, where = folder_audio(audio_dir, videos), f"audio_dir={audio_dir}"
    else:
        found, where = {v: p for v, p in corpus_audio(corpus).items() if v in set(videos)}, f"the corpus {corpus.path}"
    missing = [v for v in videos if v not in found]
    if missing:
        log.warning("annotate export: %d of %d videos have no audio in %s (%s%s): their clips are silent and "
                    "workers would label co-speech gestures without the speech; ingest with audio=<file|folder>, "
                    "pass audio_dir=<folder>, or audio=false to export without audio on purpose", len(missing),
                    len(videos), where, ", ".join(missing[:3]), f" and {len(missing) - 3} more" if len(missing) > 3
                    else "")
    return found
