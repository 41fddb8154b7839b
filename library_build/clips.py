"""Gesture clips cut from an annotated 3D corpus, and the screening that decides which enter a library.

A clip is one annotated gesture's frames of the corpus's "3d" stream (canonical skeleton, root_rel_m), resampled
to the library frame rate when the corpus has another one, with short gaps filled. Screening is pure: it takes
clips and limits and returns the kept clips and one reject row per clip left out, with its reason.
"""

from __future__ import annotations

import logging
import re
from dataclasses import dataclass, field

import numpy as np
import pandas as pd

from tgt_dataset.errors import InputError
from tgt_dataset.skeletons import CANONICAL
from tgt_dataset.timeseries import fill_gaps, resample_length

log = logging.getLogger(__name__)

# Joints every library needs: the body frame (shoulders, spine) and both arms (Labanotation, energy, features).
REQUIRED_JOINTS = tuple(CANONICAL.index(n) for n in (
    "spine", "neck", "l_shoulder", "l_elbow", "l_wrist", "r_shoulder", "r_elbow", "r_wrist"))
WRIST_L, WRIST_R = CANONICAL.index("l_wrist"), CANONICAL.index("r_wrist")

REJECT_COLUMNS = ["id", "segment", "type", "kind", "reason", "detail", "n_frames"]


@dataclass(frozen=True, eq=False)
class GestureClip:
    """One annotated gesture with its motion. Frames are at `fps`; times are the video's seconds."""

    id: str
    segment: str
    type: str
    start: float
    end: float
    motion: np.ndarray  # (T, 13, 3) float32 canonical root_rel_m, NaN where a joint is missing
    fps: float
    words: tuple[str, ...] = ()  # representative words (Imagistic)
    concept: str = ""
    sentence: tuple[str, ...] = ()  # the segment's transcript: the context the words are embedded in
    word_positions: tuple[int, ...] = ()  # index in `sentence` of each entry of `words` (-1: not found)
    missing_fraction: float = 0.0  # frames with a required joint missing, before filling
    # the segment's motion just before and after the gesture (up to `context` frames each, gaps filled):
    # smoothing and differences near the clip's ends see the real neighbouring motion, not a padded edge
    before: np.ndarray | None = None
    after: np.ndarray | None = None

    @property
    def n_frames(self) -> int:
        return int(self.motion.shape[0])


@dataclass(frozen=True)
class Limits:
    """What a library accepts (frames at the library rate)."""

    min_frames: int = 10
    max_frames: int = 250
    max_missing_fraction: float = 0.2


def reject_row(clip_or_id, reason: str, detail: str = "", *, segment: str = "", type: str = "",
               kind: str = "gesture", n_frames: int = 0) -> dict:
    if isinstance(clip_or_id, GestureClip):
        c = clip_or_id
        return {"id": c.id, "segment": c.segment, "type": c.type, "kind": kind, "reason": reason,
                "detail": detail, "n_frames": c.n_frames}
    return {"id": str(clip_or_id), "segment": segment, "type": type, "kind": kind, "reason": reason,
            "detail": detail, "n_frames": int(n_frames)}


def rejects_frame(rows: list[dict]) -> pd.DataFrame:
    return pd.DataFrame(rows, columns=REJECT_COLUMNS).astype({"n_frames": "int64"})


# -- motion helpers --------------------------------------------------------------------------------------------
def missing_fraction(motion: np.ndarray) -> float:
    """Fraction of frames in which any required joint is missing."""
    if motion.shape[0] == 0:
        return 1.0
    return float(np.isnan(motion[:, REQUIRED_JOINTS]).any(axis=(1, 2)).mean())


_TOKEN = re.compile(r"[^\w']+")


def normalise_word(w: str) -> str:
    return _TOKEN.sub("", str(w).lower())


def locate_words(words: tuple[str, ...], sentence: tuple[str, ...], times: np.ndarray | None = None,
                 span: tuple[float, float] | None = None) -> tuple[int, ...]:
    """Index of each representative word in the sentence (-1 when absent). With word times and the gesture
    span, the occurrence nearest the span wins (a word spoken during the gesture beats an earlier one)."""
    norm = [normalise_word(s) for s in sentence]
    out = []
    used: set[int] = set()
    for w in words:
        target = normalise_word(w)
        hits = [i for i, s in enumerate(norm) if s == target and i not in used] or \
               [i for i, s in enumerate(norm) if s == target]
        if not hits:
            out.append(-1)
            continue
        if times is not None and span is not None:
            mid = times[hits]
            gap = np.maximum(0.0, np.maximum(span[0] - mid[:, 1], mid[:, 0] - span[1]))
            best = hits[int(np.argmin(gap))]
        else:
            best = hits[0]
        used.add(best)
        out.append(best)
    return tuple(out)


# -- reading ---------------------------------------------------------------------------------------------------
def extract_clips(corpus, types: tuple[str, ...], fps: float = 25.0, stream: str = "3d",
                  gestures: pd.DataFrame | None = None, progress: bool = True, context: int = 15, *,
                  workers: int = 1, executor: str = "local", ray_address: str | None = None
                  ) -> tuple[list[GestureClip], list[dict]]:
    """Cut every gesture of the given types out of an open corpus (tgt_dataset.corpus.Corpus); `gestures`
    narrows its gestures table (e.g. to one annotation source).

    The videos are the unit of work (`cut_video`, one task each), mapped by tgt's executor: this process,
    a local pool of `workers`, or Ray (`executor=ray`, `ray_address`): each task reads its video's pose
    shards itself; the clips (a few KB each) come back in the order of the segments, whatever ran them.

    Returns (clips with gaps filled, reject rows for gestures that have no usable motion)."""
    from contextlib import closing
    from functools import partial

    from tgt_dataset.executor import iter_videos

    g = corpus.gestures_df if gestures is None else gestures
    g = g[g["type"].isin(types)]
    by_segment = list(g.groupby("segment", sort=True))
    w = corpus.words_df.sort_values(["segment", "index"])
    transcripts = {sid: (tuple(str(t) for t in ws["text"]), ws[["start", "end"]].to_numpy(dtype=np.float64))
                   for sid, ws in w.groupby("segment", sort=False)}
    seg = corpus.segments_df
    video_of = dict(zip(seg["id"].astype(str), seg["video"].astype(str)))
    jobs: dict[str, list] = {}
    for sid, rows in by_segment:
        gest = tuple((str(r.id), str(r.type), float(r.start), float(r.end), tuple(str(x) for x in r.words),
                      str(getattr(r, "concept", "") or "")) for r in rows.itertuples(index=False))
        sentence, times = transcripts.get(sid, ((), np.zeros((0, 2))))
        jobs.setdefault(video_of.get(str(sid), str(sid)), []).append(
            (str(sid), corpus.pose_sources(str(sid)), gest, sentence, times))
    settings = CutSettings(str(corpus.path), stream, float(fps), int(context))
    done: dict[str, tuple[list, list]] = {}
    items = [CutJob(v, tuple(s)) for v, s in jobs.items()]
    with closing(iter_videos(partial(cut_video, settings=settings), items, workers, desc="cutting gestures",
                             executor=executor, ray_address=ray_address)) as it:
        for r in it:
            done.update(r)
    clips: list[GestureClip] = []
    rejects: list[dict] = []
    for sid, _ in by_segment:  # the segments' order, whatever order the videos came back in
        c, rj = done[str(sid)]
        clips.extend(c)
        rejects.extend(rj)
    return clips, rejects


@dataclass(frozen=True)
class CutJob:
    """One video's segments: (segment id, where its poses are stored (PoseSources), gestures (id, type,
    start, end, words, concept), transcript words, their (start, end) times)."""

    video: str
    segments: tuple


@dataclass(frozen=True)
class CutSettings:
    corpus: str
    stream: str
    fps: float
    context: int


def cut_video(job: CutJob, *, settings: CutSettings) -> dict[str, tuple[list, list]]:
    """segment id -> (clips, reject rows) for one video (extract_clips' per-video work)."""
    from pathlib import Path

    from tgt_dataset.corpus import find_stream, register_chain_skeletons

    register_chain_skeletons(settings.corpus)
    stream, fps, context = settings.stream, settings.fps, settings.context
    out = {}
    for sid, sources, gest, sentence, times in job.segments:
        clips: list[GestureClip] = []
        rejects: list[dict] = []
        out[sid] = (clips, rejects)
        seq = find_stream(sources, stream)  # only that stream's arrays are read
        if seq is None:
            for gid, gtype, *_ in gest:
                rejects.append(reject_row(gid, "no_pose", f"segment has no {stream!r} stream", segment=sid,
                                          type=gtype))
            continue
        if seq.skeleton != "canonical" or seq.space != "root_rel_m" or seq.dims != 3:
            raise InputError(Path(next(s.path for s in sources)),
                             f"stream {stream!r} must be canonical root_rel_m 3D, got {seq.skeleton} "
                             f"{seq.space} {seq.dims}D", record=sid)
        for gid, gtype, start, end, words, concept in gest:
            a = int(round((start - seq.start) * seq.fps))
            b = int(round((end - seq.start) * seq.fps))
            if a < 0 or b > seq.n_frames + 1 or b <= a:
                rejects.append(reject_row(gid, "outside_pose",
                                          f"frames {a}-{b} outside the stream's 0-{seq.n_frames}",
                                          segment=sid, type=gtype))
                continue
            b = min(b, seq.n_frames)
            pad = int(round(context * seq.fps / fps))
            a0, b1 = max(0, a - pad), min(seq.n_frames, b + pad)
            raw = seq.positions[a0:b1]
            missing = missing_fraction(seq.positions[a:b])
            padded = fill_gaps(np.asarray(raw, np.float32))[0]  # held at the ends
            n_before, n_clip = a - a0, b - a
            if seq.fps != fps:  # resample the padded stretch, then find the clip inside it again
                scale = fps / seq.fps
                n_before, n_clip = int(round(n_before * scale)), max(1, int(round(n_clip * scale)))
                n_total = max(n_before + n_clip, int(round(raw.shape[0] * scale)))
                # blended in float32, frames on the grid too: how every library was made
                padded = resample_length(padded, n_total, shorten="interpolate", exact_frames=False,
                                         dtype=np.float32) if not np.isnan(padded).all() else np.full(
                    (n_total,) + raw.shape[1:], np.nan, np.float32)
            clips.append(GestureClip(
                id=gid, segment=sid, type=gtype, start=float(start), end=float(end),
                motion=padded[n_before:n_before + n_clip], fps=float(fps), words=words, concept=concept,
                sentence=sentence,
                word_positions=locate_words(words, sentence, times, (float(start), float(end))),
                missing_fraction=missing, before=padded[:n_before], after=padded[n_before + n_clip:]))
    return out


def screen(clips: list[GestureClip], limits: Limits) -> tuple[list[GestureClip], list[dict]]:
    """Keep clips within the length limits and with few enough missing frames; a reject row for each other."""
    kept, rejects = [], []
    for c in clips:
        if c.n_frames < limits.min_frames:
            rejects.append(reject_row(c, "too_short", f"{c.n_frames} frames < {limits.min_frames}"))
        elif c.n_frames > limits.max_frames:
            rejects.append(reject_row(c, "too_long", f"{c.n_frames} frames > {limits.max_frames}"))
        elif c.missing_fraction > limits.max_missing_fraction or np.isnan(c.motion[:, REQUIRED_JOINTS]).any():
            rejects.append(reject_row(c, "missing_joints", f"{c.missing_fraction:.0%} of frames miss an arm or "
                                      f"torso joint (limit {limits.max_missing_fraction:.0%})"))
        else:
            kept.append(c)
    return kept, rejects


def select_source(gestures: pd.DataFrame, source: str) -> pd.DataFrame:
    """Gestures of one annotation source. "auto": the crowd consensus (source "crowd:*") when the corpus has
    it, else every gesture; "all": every gesture; otherwise sources equal to or starting with `source`."""
    src = gestures["source"].astype(str)
    if source == "all":
        return gestures
    if source == "auto":
        crowd = src.str.startswith("crowd")
        return gestures[crowd] if crowd.any() else gestures
    return gestures[(src == source) | src.str.startswith(source + ":")]
