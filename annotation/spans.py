"""Worker answers (docs/formats/mturk-hit.md) as spans, and spans as per-frame and per-word labels.

Times are seconds relative to the clip start. A label code is an index into GESTURE_TYPES; -1 = unlabelled
(no span covers that frame or word), which aggregation treats as "no judgement", not as a class.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass

import numpy as np

from tgt_dataset.errors import TgtError
from tgt_dataset.records import GESTURE_TYPES, GestureType

TYPE_INDEX = {t: i for i, t in enumerate(GESTURE_TYPES)}
UNLABELLED = -1


@dataclass(frozen=True)
class Span:
    start: float
    end: float
    type: str
    words: tuple[int, ...] = ()  # indices into the clip's transcript (representative words)

    @property
    def duration(self) -> float:
        return self.end - self.start


@dataclass(frozen=True)
class ParsedSpan:
    """One span of an answer as read, with what was wrong with it ("" when sound)."""

    span: Span | None
    problem: str = ""


def parse_answer(text, duration: float | None = None, n_words: int | None = None) -> tuple[list[ParsedSpan], str, str]:
    """Parse an `Answer.annotation` JSON string -> (spans, comment, problem with the whole answer).

    Accepts `{"spans": [...], "comment": ...}` or a bare list of spans; numbers given as strings; type
    spellings GestureType.parse knows. Swapped start/end are swapped back; times are clipped to
    [0, duration] when known; word indices outside the transcript are dropped and noted. A span that cannot
    be read is kept as ParsedSpan(None, problem) so the caller can record it."""
    if text is None or (isinstance(text, float) and math.isnan(text)) or str(text).strip() == "":
        return [], "", "empty answer"
    try:
        obj = json.loads(str(text))
    except ValueError as e:
        return [], "", f"answer is not JSON ({e.msg} at char {e.pos})"
    except RecursionError:
        return [], "", "answer is not JSON (nested too deeply)"
    if isinstance(obj, list):
        obj = {"spans": obj}
    if not isinstance(obj, dict) or not isinstance(obj.get("spans", []), list):
        return [], "", "answer must be an object with a list 'spans'"
    comment = str(obj.get("comment", "") or "")
    out = [_parse_span(s, duration, n_words) for s in obj.get("spans", [])]
    return out, comment, ""


def _parse_span(s, duration, n_words) -> ParsedSpan:
    if not isinstance(s, dict):
        return ParsedSpan(None, f"span is not an object: {str(s)[:40]!r}")
    try:
        start, end = float(s["start"]), float(s["end"])
    except (KeyError, TypeError, ValueError):
        return ParsedSpan(None, f"span needs numeric start and end, got {str(s)[:60]!r}")
    if not (math.isfinite(start) and math.isfinite(end)):
        return ParsedSpan(None, "span start/end not finite")
    try:
        typ = GestureType.parse(s.get("type", "")).value
    except TgtError:
        return ParsedSpan(None, f"unknown type {s.get('type')!r}")
    notes = []
    if end < start:
        start, end = end, start
        notes.append("start/end swapped")
    if duration is not None and (start < 0 or end > duration + 1e-6):
        start, end = max(0.0, start), min(float(duration), end)
        notes.append("clipped to the clip")
    if end <= start:
        return ParsedSpan(None, "span has no duration" + (f" ({'; '.join(notes)})" if notes else ""))
    raw_words = s.get("words", []) or []
    words = []
    for w in raw_words if isinstance(raw_words, list) else [raw_words]:
        try:
            wi = int(w)
        except (TypeError, ValueError):
            notes.append(f"word {w!r} is not an index")
            continue
        if wi < 0 or (n_words is not None and wi >= n_words):
            notes.append(f"word index {wi} outside the transcript")
            continue
        words.append(wi)
    return ParsedSpan(Span(start, end, typ, tuple(sorted(set(words)))), "; ".join(notes))


def spans_from_records(records) -> list[Span]:
    """Span objects from rows with start, end, type, words (e.g. judgements or attention gold JSON)."""
    out = []
    for r in records:
        get = r.get if isinstance(r, dict) else (lambda k, d=None, r=r: getattr(r, k, d))
        out.append(Span(float(get("start")), float(get("end")), GestureType.parse(get("type")).value,
                        tuple(int(w) for w in (get("words", ()) or ()))))
    return out


def frame_labels(spans: list[Span], n_frames: int, fps: float) -> np.ndarray:
    """(n_frames,) label codes: frame f takes the span containing its centre (f + 0.5) / fps; where spans
    overlap, the later-starting one wins."""
    out = np.full(n_frames, UNLABELLED, dtype=np.int64)
    centres = (np.arange(n_frames) + 0.5) / fps
    for sp in sorted(spans, key=lambda s: s.start):
        out[(centres >= sp.start) & (centres < sp.end)] = TYPE_INDEX[sp.type]
    return out


def frame_coverage(spans: list[Span], n_frames: int, fps: float) -> np.ndarray:
    return frame_labels(spans, n_frames, fps) != UNLABELLED


def word_labels(spans: list[Span], starts, ends) -> np.ndarray:
    """Per-word label codes: the span overlapping the word longest; a zero-length word takes the span
    containing it. -1 where no span touches the word."""
    starts = np.asarray(starts, dtype=float)
    ends = np.asarray(ends, dtype=float)
    out = np.full(len(starts), UNLABELLED, dtype=np.int64)
    if not len(spans) or not len(starts):
        return out
    s = np.array([sp.start for sp in spans])
    e = np.array([sp.end for sp in spans])
    overlap = np.minimum(ends[:, None], e[None, :]) - np.maximum(starts[:, None], s[None, :])
    point = (ends - starts <= 1e-9)[:, None] & (starts[:, None] >= s[None, :]) & (starts[:, None] < e[None, :])
    overlap = np.where(point, 1e-9, overlap)
    best = np.argmax(overlap, axis=1)
    hit = overlap[np.arange(len(starts)), best] > 0
    types = np.array([TYPE_INDEX[sp.type] for sp in spans])
    out[hit] = types[best[hit]]
    return out


def overlap_seconds(a_start: float, a_end: float, b_start: float, b_end: float) -> float:
    return max(0.0, min(a_end, b_end) - max(a_start, b_start))


def frame_agreement(answer: list[Span], gold: list[Span], fps: float = 100.0) -> float:
    """Share of gold-covered time where the answer gives the gold type (docs/formats/mturk-hit.md: the
    attention-check score). NaN when the gold covers no time."""
    if not gold:
        return float("nan")
    end = max(max(s.end for s in gold), max((s.end for s in answer), default=0.0))
    n = int(math.ceil(end * fps)) + 1
    g = frame_labels(gold, n, fps)
    a = frame_labels(answer, n, fps)
    covered = g != UNLABELLED
    return float((a[covered] == g[covered]).mean()) if covered.any() else float("nan")
