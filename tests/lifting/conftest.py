"""Fixtures for the lifting tests: tiny corpora of smooth gesturing (tgt_dataset.testing) and a lifter trained on
one."""

from __future__ import annotations

from pathlib import Path

import pytest

from tgt_dataset.testing import one_torch_thread, tiny_corpus
from tgt_dataset.testing import tiny_lifter as train_tiny_lifter

# one segment a speaker of smooth gesturing on the canonical skeleton, the three speakers of different sizes
MOTION = dict(motion="smooth", sizes=(0.9, 1.0, 1.1), stage="test_motion")


@pytest.fixture(scope="session", autouse=True)
def one_thread():
    """Tiny networks on a shared 2-core machine run several times faster on one thread."""
    with one_torch_thread():
        yield


@pytest.fixture(scope="session")
def motion_corpus(tmp_path_factory) -> Path:
    """3 speakers, 6 s each, 3D only."""
    return tiny_corpus(tmp_path_factory.mktemp("lift") / "motion", videos=3, gestures_per_segment=6, **MOTION)


@pytest.fixture(scope="session")
def corpus_2d(tmp_path_factory) -> Path:
    """2 speakers, 4 s each, 3D and the BODY_25 2D a frontal camera sees of it."""
    return tiny_corpus(tmp_path_factory.mktemp("lift") / "corpus2d", videos=2, gestures_per_segment=4, seed=5,
                       streams=("3d", "2d"), **MOTION)


@pytest.fixture(scope="session")
def tiny_lifter(motion_corpus):
    """A small lifter really trained on the motion corpus (a few seconds) -> (lifter, history)."""
    return train_tiny_lifter(motion_corpus)
