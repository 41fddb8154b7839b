"""Cutting a video (or a recording) into segments: by word-timing files, by fixed-length clips, or whole.

Rules, in order:
1. `clip_seconds > 0`: consecutive clips of that length over the video (the last one may be shorter); each
   clip gets the words whose midpoint falls inside it.
2. word-timing files: each file is one segment spanning its words (from the first word's start to the last
   word's end), or, with `split_pause > 0`, one segment per run of words between silences of at least
   `split_pause` seconds. For a recording without poses, a file that is one segment spans the file's own
   span (TextGrid xmin..xmax, the project JSON's duration) or else its audio, when either is known.
3. otherwise the whole video is one segment.
"""

from __future__ import annotations

from dataclasses import dataclass

from tgt_dataset.records import WordTiming

from .common import words_within
from .words import WordFile, split_at_pauses


@dataclass(frozen=True)
class SegmentPlan:
    id: str
    start: float
    end: float
    words: tuple[WordTiming, ...]
    notes: tuple[str, ...] = ()


def plan_segments(video: str, span: tuple[float, float] | None, word_files: list[WordFile], *,
                  clip_seconds: float = 0.0, split_pause: float = 0.0,
                  use_file_span: bool = False) -> list[SegmentPlan]:
    """Segments of one video. span: (start, end) of its poses or audio in seconds, None when unknown."""
    all_words = sorted((w for f in word_files for w in f.words), key=lambda w: (w.start, w.end))
    notes = tuple(n for f in word_files for n in f.notes)
    given = span
    if span is None:
        lo = min((f.start for f in word_files if f.start is not None), default=0.0)
        hi = max([f.end for f in word_files if f.end is not None] + [w.end for w in all_words], default=0.0)
        span = (lo, hi)
    start, end = span
    if clip_seconds and clip_seconds > 0:
        out, k, t = [], 0, start
        while t < end - 1e-9:
            e = min(end, t + clip_seconds)
            out.append(SegmentPlan(f"{video}_{k:03d}", t, e, words_within(all_words, t, e), notes))
            k, t = k + 1, e
        return out
    if any(f.words for f in word_files):
        out = []
        for f in word_files:
            if not f.words:
                continue
            groups = split_at_pauses(list(f.words), split_pause) if split_pause > 0 else [list(f.words)]
            for g in groups:
                a, b = g[0].start, g[-1].end
                if use_file_span and len(groups) == 1:
                    own = (f.start, f.end) if f.start is not None and f.end is not None else given
                    if own is not None:
                        a, b = min(a, own[0]), max(b, own[1])
                out.append(SegmentPlan("", a, b, tuple(g), f.notes))
        out.sort(key=lambda p: (p.start, p.end))
        if len(out) == 1:
            return [SegmentPlan(video, out[0].start, out[0].end, out[0].words, out[0].notes)]
        return [SegmentPlan(f"{video}_{k:03d}", p.start, p.end, p.words, p.notes) for k, p in enumerate(out)]
    return [SegmentPlan(video, start, end, tuple(all_words), notes)]
