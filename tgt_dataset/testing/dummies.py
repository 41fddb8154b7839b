"""Tiny corpora for tests, written by the real corpus writer.

A tiny corpus is videos of back-to-back segments; a segment is back-to-back gestures, each spoken over by a
short phrase whose words decide its type: an Imagistic phrase is an article and a word of its concept (its
representative word, the gesture's `words`; the concepts taken in turn, so each has as many gestures), a Beat
phrase emphasis ("really important"), a No-Gesture phrase filler ("um so"). Poses are typed gestures (each
gesture moves as its type and concept say, poses.typed_gesture) or smooth gesturing over the whole segment
(poses.gesture_motion), as a 3D stream and/or the 2D a frontal camera and detector see of it. Every draw comes
from the seed: the same options give the same corpus, byte for byte.

    from tgt_dataset.testing import tiny_corpus
    corpus = tiny_corpus(tmp_path / "corpus", videos=2, streams=("3d", "2d"))

tiny_corpus_data gives the same contents in memory (to change them before writing with write_corpus_artifact);
with_streams puts given pose streams on one of its segments.
"""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import numpy as np

from tgt_dataset.artifacts import artifact_writer
from tgt_dataset.corpus import CorpusData, write_corpus
from tgt_dataset.records import GESTURE_TYPES, GestureAnnotation, PoseSequence, Segment, WordTiming

from .poses import J, body25_view, concept_keys, gesture_motion, typed_gesture

CONCEPT_WORDS = {
    "round": ("ball", "circle", "globe"), "big": ("huge", "enormous", "giant"), "up": ("rise", "climb", "lift"),
    "here": ("this", "here"), "away": ("gone", "away", "far"), "small": ("tiny", "little"),
    "wall": ("wall", "barrier"), "open": ("open", "welcome"),
}
ARTICLES = ("a", "the")
BEAT_PHRASES = (("really", "important"), ("never", "ever"), ("very", "much"), ("truly", "key"))
NO_GESTURE_PHRASES = (("um", "so"), ("well", "then"), ("you", "know"), ("and", "uh"))
GAP_WORD = "like"  # said between two gestures with gap_words=True: a word in no gesture
ORDERS = ("cycle", "shuffle", "random")
STREAMS = ("3d", "2d")
MOTIONS = ("typed", "smooth")
# what the gesture libraries are built from: 12 segments of 9 gestures of 25 to 59 frames, 3 of each type in
# each segment in a random order, all in the train split
LIBRARY_CORPUS = dict(videos=3, segments_per_video=4, gestures_per_segment=9, order="shuffle", gesture_s=(1.0, 2.4),
                      splits=("train",))


def concept_words(n: int) -> dict[str, tuple[str, ...]]:
    """n concepts and their words: the named ones first, then numbered ones with their own made-up words."""
    names = list(CONCEPT_WORDS)[:n]
    out = {c: CONCEPT_WORDS[c] for c in names}
    out.update({f"concept{i}": (f"word{i}a", f"word{i}b") for i in range(len(names), n)})
    return out


def tiny_words(texts, start: float, end: float) -> tuple[WordTiming, ...]:
    """Words said one after the other, evenly over start..end."""
    edges = np.linspace(start, end, len(texts) + 1)
    return tuple(WordTiming(str(w), float(a), float(b)) for w, a, b in zip(texts, edges[:-1], edges[1:]))


def gesture_types(rng, n: int, order: str) -> list[str]:
    """cycle: Beat, Imagistic, No-Gesture, Beat, ...; shuffle: the same counts in a random order; random: drawn."""
    if order == "cycle":
        return [GESTURE_TYPES[k % 3] for k in range(n)]
    if order == "shuffle":
        return [str(t) for t in rng.permutation([GESTURE_TYPES[k % 3] for k in range(n)])]
    if order == "random":
        return [str(t) for t in rng.choice(GESTURE_TYPES, size=n)]
    raise ValueError(f"order must be one of {ORDERS}, got {order!r}")


def phrase(rng, gesture_type: str, its_words: tuple[str, ...] = (), remark_words: int = 1):
    """-> (the words said over a gesture of this type, its representative words): an Imagistic gesture's are
    `remark_words` of its concept's words `its_words`, said after an article."""
    if gesture_type == "Imagistic":
        words = tuple(str(w) for w in rng.choice(its_words, remark_words, replace=False))
        return (str(rng.choice(ARTICLES)),) + words, words
    pool = BEAT_PHRASES if gesture_type == "Beat" else NO_GESTURE_PHRASES
    return pool[int(rng.integers(len(pool)))], ()


def _frames(rng, gesture_s, fps: float) -> int:
    if isinstance(gesture_s, (int, float)):
        return int(round(gesture_s * fps))
    lo, hi = gesture_s
    return int(rng.integers(round(lo * fps), round(hi * fps)))


def tiny_corpus_data(*, videos: int = 3, segments_per_video: int = 1, gestures_per_segment: int = 3,
                     order: str = "cycle", gesture_s=1.0, fps: float = 25.0, streams=("3d",), motion: str = "typed",
                     concepts: int = 6, remark_words: int = 1, missing_every: int = 0, gap_words: bool = False,
                     splits=("train", "val", "test"), sizes=(1.0,), pause_s: float = 1.0, seed: int = 0) -> CorpusData:
    """The contents of a tiny corpus (see the module's docstring).

    Segment `talk{v}_{s}` of video `talk{v}` (speaker `spk{v}`), split `splits[k % len(splits)]` for the k-th
    segment, starts `pause_s` after the one before it. gesture_s: each gesture's length in seconds, or a
    (low, high) range to draw lengths from. streams: "3d" (canonical, root_rel_m) and/or "2d" (BODY_25
    pixels with confidence); () for words and gestures only. motion: "typed" or "smooth"; sizes: a body scale
    per video, cycled. remark_words: representative words per Imagistic gesture (at most 2: the fewest words
    a concept has). missing_every: every n-th frame loses its left wrist (NaN in 3D, confidence 0 in 2D).
    gap_words: a word said after each gesture's phrase, outside the gesture."""
    if motion not in MOTIONS:
        raise ValueError(f"motion must be one of {MOTIONS}, got {motion!r}")
    if not set(streams) <= set(STREAMS):
        raise ValueError(f"streams must be among {STREAMS}, got {streams!r}")
    words_of = concept_words(concepts)
    names = list(words_of)
    keys = dict(zip(names, concept_keys(np.random.default_rng(seed), concepts)))
    data, n_imagistic = CorpusData(), 0
    for v in range(videos):
        t0 = 0.0
        for s in range(segments_per_video):
            rng = np.random.default_rng((seed, v, s))  # each segment its own stream of draws
            motion_seed, view_seed = (int(x) for x in rng.integers(2**31, size=2))
            moving = np.random.default_rng(motion_seed)  # the motion's own draws: words alike with or without
            sid, k = f"talk{v}_{s}", v * segments_per_video + s
            words, parts, cursor = [], [], 0
            for g, typ in enumerate(gesture_types(rng, gestures_per_segment, order)):
                n = _frames(rng, gesture_s, fps)
                concept = names[n_imagistic % len(names)] if typ == "Imagistic" else ""  # each concept in turn
                n_imagistic += typ == "Imagistic"
                said, rep = phrase(rng, typ, words_of.get(concept, ()), remark_words)
                timed = tiny_words(said + ((GAP_WORD,) if gap_words else ()), t0 + cursor / fps,
                                   t0 + (cursor + n) / fps)
                words += timed
                data.gestures.append(GestureAnnotation(
                    segment=sid, start=timed[0].start, end=timed[len(said) - 1].end, type=typ,
                    words=rep, id=f"{sid}_g{g}", concept=concept, source="ground_truth"))
                if motion == "typed" and streams:
                    parts.append(typed_gesture(moving, typ, n, keys.get(concept)))
                cursor += n
            seg = Segment(sid, f"talk{v}", f"spk{v}", t0, t0 + cursor / fps, tuple(words), splits[k % len(splits)])
            data.segments.append(seg)
            if streams:
                size = sizes[v % len(sizes)]
                pos = np.concatenate(parts) if motion == "typed" else gesture_motion(cursor / fps, fps, motion_seed)
                pos = (pos * np.float32(size)).astype(np.float32)
                if missing_every:
                    pos[::missing_every, J("l_wrist")] = np.nan
                data.poses[sid] = {}
                if "3d" in streams:
                    data.poses[sid]["3d"] = PoseSequence(pos, fps, "canonical", "root_rel_m", start=t0)
                if "2d" in streams:
                    uv, conf = body25_view(pos, seed=view_seed)
                    data.poses[sid]["2d"] = PoseSequence(uv, fps, "openpose_body25", "image_px", start=t0,
                                                         confidence=conf)
            t0 = seg.end + pause_s
    return data


def with_streams(data: CorpusData, streams: dict[str, PoseSequence], segment: int = 0) -> CorpusData:
    """`data` with `streams` as the only poses of its segment number `segment`: the segment ends where they do
    (they start at its start), and the words and gestures past that end are left out."""
    seg = data.segments[segment]
    seq = next(iter(streams.values()))
    end = seg.start + seq.n_frames / seq.fps
    seg = replace(seg, end=end, words=tuple(w for w in seg.words if w.end <= end + 1e-9))
    segments = data.segments[:segment] + [seg] + data.segments[segment + 1:]
    gestures = [g for g in data.gestures if g.segment != seg.id or g.end <= end + 1e-9]
    return replace(data, segments=segments, gestures=gestures, poses={**data.poses, seg.id: dict(streams)})


def write_corpus_artifact(path, data: CorpusData, stage: str = "test") -> Path:
    """Write `data` as a corpus artifact at `path` (the real writer, with its _stage.json) -> the path."""
    with artifact_writer(path, stage) as w:
        write_corpus(w, data)
    return Path(path)


def tiny_corpus(path, *, stage: str = "test", **options) -> Path:
    """A tiny corpus artifact at `path` (options: tiny_corpus_data's) -> the path."""
    return write_corpus_artifact(path, tiny_corpus_data(**options), stage)
