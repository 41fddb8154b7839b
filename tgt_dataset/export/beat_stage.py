"""`tgt export beat`: a corpus's segments as BEAT takes (export/beat.py says the layout), written to a temporary
folder and renamed into place, with `_stage.json` and `takes.csv` (take, segment, video, speaker, start, end)."""

from __future__ import annotations

import csv
import io
import logging
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..artifacts import artifact_writer, check_can_write
from ..errors import TgtError
from ..params import Common, build_params
from .beat import sem_text, take_names, textgrid_text

log = logging.getLogger(__name__)


@dataclass(frozen=True, kw_only=True)
class ExportBeatOptions(Common):
    """configs/export_beat.yaml."""

    corpus: str
    out: str
    stream: str = "3d"
    audio: bool = True
    max_segments: int = 0


def export_beat_command(cfg: dict) -> None:
    import soundfile as sf

    from ..corpus import read_corpus
    from ..corpus_audio import corpus_audio
    from .bvh import write_bvh

    o = build_params(ExportBeatOptions, cfg, "export beat")
    check_can_write(o.out, o.overwrite, {"corpus": o.corpus})
    corpus = read_corpus(o.corpus)
    segs = [s for s in corpus.segments() if corpus.has_poses(s.id) and o.stream in corpus.streams(s.id)]
    if not segs:
        raise TgtError(f"export beat: {corpus.path} has no segment with a {o.stream!r} stream (BEAT takes carry "
                       "motion; lift a 2D corpus first, or pass stream=<name>)")
    if o.max_segments and o.max_segments > 0:
        segs = segs[: o.max_segments]
    names = take_names(segs)
    audio = corpus_audio(corpus) if o.audio else {}
    missing = sorted({s.video for s in segs} - set(audio)) if o.audio else []
    if missing:
        log.warning("export beat: %d video(s) have no audio in the corpus (%s): their takes have no .wav",
                    len(missing), ", ".join(missing[:3]))
    gestures: dict[str, list] = {}
    for g in corpus.gestures():
        gestures.setdefault(g.segment, []).append(g)
    rows, past = [], []
    with artifact_writer(o.out, "export_beat", inputs={"corpus": corpus.path}, config=cfg,
                         overwrite=o.overwrite) as w:
        for s in segs:
            take = names[s.id]
            seq = corpus.pose(s.id, o.stream)
            pos = np.asarray(seq.positions, np.float64)
            duration = len(pos) / float(seq.fps)
            # a take is as long as its motion: words and gestures past it cannot go into it (said, not dropped
            # in silence)
            n_words = sum(1 for x in s.words if x.start - s.start >= duration)
            n_gest = sum(1 for g in gestures.get(s.id, []) if g.start - s.start >= duration)
            if n_words or n_gest:
                past.append(f"{s.id}: {n_words} word(s), {n_gest} gesture(s) after its {duration:.2f} s of motion")
            write_bvh(w.file(f"{take}.bvh"), pos, float(seq.fps))
            w.file(f"{take}.TextGrid").write_text(textgrid_text(s.words, s.start, duration), encoding="utf-8")
            w.file(f"{take}.txt").write_bytes(sem_text(gestures.get(s.id, []), s.start, duration).encode("utf-8"))
            if s.video in audio:
                info = sf.info(str(audio[s.video]))
                a = int(round(s.start * info.samplerate))
                wav, sr = sf.read(str(audio[s.video]), start=a, stop=a + int(round(duration * info.samplerate)),
                                  dtype="float32", always_2d=True)
                sf.write(str(w.file(f"{take}.wav")), wav[:, 0], sr, subtype="PCM_16")
            rows.append({"take": take, "segment": s.id, "video": s.video, "speaker": s.speaker,
                         "start": f"{s.start:.3f}", "end": f"{s.start + duration:.3f}"})
        buf = io.StringIO()
        writer = csv.DictWriter(buf, fieldnames=list(rows[0]))
        writer.writeheader()
        writer.writerows(rows)
        w.file("takes.csv").write_text(buf.getvalue())
        w.counts.update(takes=len(rows), with_audio=sum(1 for s in segs if s.video in audio),
                        segments_cut_to_motion=len(past))
    if past:
        log.warning("export beat: %d take(s) cut to their motion, what lay past it left out: %s%s", len(past),
                    "; ".join(past[:3]), f"; and {len(past) - 3} more" if len(past) > 3 else "")
    print(f"exported {len(rows)} BEAT takes ({sum(1 for s in segs if s.video in audio)} with speech) -> {o.out}")
