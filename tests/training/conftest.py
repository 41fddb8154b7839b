"""The training tests' corpus: tgt_dataset.testing's tiny corpus as text (words and gestures, no poses, 3 concepts),
6 videos of 4 segments of 4 gestures of types drawn at random, all in the train split (re-split by video)."""

from __future__ import annotations

import pytest

from tgt_dataset.testing import tiny_corpus

TEXT = dict(videos=6, segments_per_video=4, gestures_per_segment=4, order="random", concepts=3, streams=(),
            splits=("train",))


def text_corpus(path, **options):
    """A text corpus like the fixture's, `options` (tiny_corpus's) changing it."""
    return tiny_corpus(path, stage="test_corpus", **{**TEXT, **options})


@pytest.fixture(scope="session")
def training_corpus(tmp_path_factory):
    return text_corpus(tmp_path_factory.mktemp("corpus") / "corpus")


@pytest.fixture(scope="session")
def corpus_writer():
    """text_corpus(path, **options) -> path (tests that need their own small corpus)."""
    return text_corpus
