"""Small annotated corpora written with write_corpus: phrases whose words decide their gesture type."""

from __future__ import annotations

import numpy as np
import pytest

from tgt_dataset.artifacts import artifact_writer
from tgt_dataset.corpus import CorpusData, write_corpus
from tgt_dataset.records import GestureAnnotation, Segment, WordTiming

IMAGISTIC = [("a", "big", "ball"), ("the", "round", "circle"), ("a", "tall", "tower"), ("the", "long", "road"),
             ("a", "small", "box"), ("the", "wide", "river")]
BEAT = [("really", "important"), ("never", "ever"), ("very", "much"), ("truly", "key")]
NONE = [("um", "so"), ("well", "then"), ("you", "know"), ("and", "uh")]


def make_corpus_data(n_videos: int = 6, segs_per_video: int = 4, phrases: int = 4, seed: int = 0,
                     gap: bool = False) -> CorpusData:
    rng = np.random.default_rng(seed)
    segments, gestures = [], []
    kinds = [("Imagistic", IMAGISTIC), ("Beat", BEAT), ("No-Gesture", NONE)]
    for v in range(n_videos):
        t = 0.0
        for s in range(segs_per_video):
            sid = f"v{v}_s{s}"
            start, words = t, []
            for p in range(phrases):
                kind, pool = kinds[int(rng.integers(3))]
                phrase = pool[int(rng.integers(len(pool)))]
                g0 = t
                for w in phrase:
                    words.append(WordTiming(w, t, t + 0.3))
                    t += 0.35
                remark = (phrase[-1],) if kind == "Imagistic" else ()
                gestures.append(GestureAnnotation(segment=sid, start=g0, end=t, type=kind, words=remark,
                                                  id=f"{sid}_g{p}", source="ground_truth"))
                if gap:  # an unannotated word between spans
                    words.append(WordTiming("like", t, t + 0.3))
                    t += 0.35
            segments.append(Segment(id=sid, video=f"vid{v}", speaker=f"spk{v}", start=start, end=t,
                                    words=tuple(words), split="train"))
            t += 1.0
    return CorpusData(segments=segments, gestures=gestures)


def write_tiny_corpus(path, **kw):
    with artifact_writer(path, "test_corpus") as w:
        write_corpus(w, make_corpus_data(**kw))
    return path


@pytest.fixture(scope="session")
def corpus_writer():
    """write_tiny_corpus(path, **kw) -> path (tests that need their own small corpus)."""
    return write_tiny_corpus


@pytest.fixture(scope="session")
def tiny_corpus(tmp_path_factory):
    return write_tiny_corpus(tmp_path_factory.mktemp("corpus") / "corpus")
