"""`tgt train baseline name=yoon2019|gesticulator`: the paper's comparison systems trained on a corpus with 3D
motion, word timings and (for Gesticulator) the talks' speech; a model folder that `tgt eval motion` and
`tgt study export` take as systems `yoon2019` and `gesticulator` (training/motion_baselines.py)."""

from __future__ import annotations

import logging
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np

from tgt_dataset.artifacts import artifact_writer, check_can_write
from tgt_dataset.errors import TgtError
from tgt_dataset.params import Common, build_params
from tgt_dataset.segment_record import SEGMENTS_FILE

from training import motion_baselines as MB

log = logging.getLogger(__name__)


@dataclass(frozen=True, kw_only=True)
class BaselineOptions(Common):
    """configs/train_baseline.yaml."""

    name: str
    corpus: str
    audio_dir: str | None
    out: str
    split: str = "auto"
    stream: str = "3d"
    fps: float = 25.0
    encoder: str | None = None
    epochs: int | None = None
    threads: int = 1
    max_segments: int = 0
    progress: bool = True
    yoon2019: MB.YoonSettings = MB.YoonSettings()
    gesticulator: MB.GesticulatorSettings = MB.GesticulatorSettings()


def training_clips(o: BaselineOptions, corpus, segs) -> list[MB.Clip]:
    """The segments' bone directions at o.fps, their words in clip time and (when found) their speech."""
    from evaluation.stage import at_rate, segment_speech
    from tgt_dataset.records import WordTiming

    clips, no_audio = [], 0
    for seg in segs:
        m = at_rate(corpus.pose(seg.id, o.stream), o.fps)
        sp = segment_speech(o.audio_dir, seg) if o.audio_dir and Path(o.audio_dir).is_dir() else None
        if sp is None:
            no_audio += 1
            if o.name == "gesticulator":
                continue
            words = [WordTiming(w.text, max(0.0, w.start - seg.start), max(0.0, w.end - seg.start))
                     for w in seg.words]
            audio, sr = None, 0
        else:
            audio, sr, words = sp
        clips.append(MB.Clip(seg.id, MB.bone_directions(m), list(words), audio, int(sr), len(m)))
    if no_audio:
        log.warning("%d of %d segments have no speech in %s (<video>.wav)%s", no_audio, len(segs), o.audio_dir,
                    ": gesticulator leaves them out" if o.name == "gesticulator" else "")
    if not clips:
        raise TgtError(f"train baseline {o.name}: no segment of {corpus.path} has its speech in {o.audio_dir} "
                       "(<video>.wav); set audio_dir=<folder of the talks' WAVs>")
    return clips


def train_baseline_command(cfg: dict) -> None:
    from library_build.heldout import resolve_split, segment_record
    from tgt_dataset.corpus import read_corpus
    from tgt_dataset.lifting.stage import set_threads

    o = build_params(BaselineOptions, cfg, "train baseline")
    MB.settings_class(o.name)  # an unknown name is refused before any work
    if not o.fps > 0:
        raise TgtError(f"train baseline: fps={o.fps}; expected a frame rate above 0")
    settings = getattr(o, o.name)
    if o.epochs is not None:
        settings = replace(settings, epochs=int(o.epochs))
    if settings.epochs < 1:
        raise TgtError(f"train baseline: epochs={settings.epochs}; expected at least 1")
    check_can_write(o.out, o.overwrite, {"corpus": o.corpus, "audio_dir": o.audio_dir})
    set_threads(o.threads)
    corpus = read_corpus(o.corpus)
    split = resolve_split(corpus, o.split)
    segs = [s for s in corpus.segments() if (split == "all" or s.split == split) and corpus.has_poses(s.id)
            and o.stream in corpus.streams(s.id)]
    if not segs:
        raise TgtError(f"{corpus.path}: no {split!r} segment with a {o.stream!r} pose stream to train on")
    if o.max_segments and o.max_segments > 0:
        segs = segs[: o.max_segments]
    clips = training_clips(o, corpus, segs)
    words = MB.WordVectors(o.encoder, "cpu")
    lengths = MB.bone_lengths([np.asarray(corpus.pose(c.id, o.stream).positions, np.float64) for c in clips])
    if not np.isfinite(lengths).all():
        raise TgtError(f"{corpus.path}: a bone of the canonical skeleton is missing in every training frame")
    model, losses = MB.train(o.name, clips, settings, words, o.fps, lengths, o.seed, o.progress)
    inputs = {"corpus": o.corpus}
    if o.audio_dir and Path(o.audio_dir).is_dir():
        inputs["audio_dir"] = o.audio_dir
    with artifact_writer(o.out, MB.STAGE, inputs=inputs, config=cfg, overwrite=o.overwrite) as w:
        MB.save(model, w.path)
        w.write_json("losses.json", losses)
        # what it has seen: eval motion and study export refuse to score it on these segments
        w.write_json(SEGMENTS_FILE, segment_record(corpus, [c.id for c in clips], split))
        w.counts.update(segments=len(clips), windows=int(model.meta["training_windows"]), epochs=len(losses))
    n_par = sum(p.numel() for p in model.net.parameters())
    print(f"trained {o.name} ({n_par:,} parameters) on {len(clips)} segments "
          f"({model.meta['training_windows']} windows), {len(losses)} epochs: final loss {losses[-1]:.4f} -> {o.out}")
