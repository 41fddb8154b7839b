"""Tiny models for tests: a context-free word embedder (a stand-in for the text encoder) and a small frame
lifter really trained in seconds. (The tiny random BERT is the text encoder's own `encoder=tiny`.)"""

from __future__ import annotations

import zlib
from contextlib import contextmanager

import numpy as np

EMBED_DIM = 32
# a 64-unit frame lifter trained for a few seconds: enough to beat the mean pose on a tiny corpus
TINY_LIFTER = dict(hidden=64, steps_per_epoch=60, max_epochs=4, patience=2, val_poses=300, stat_poses=2000)


def word_embedding(word: str, dim: int = EMBED_DIM) -> np.ndarray:
    """A fixed random unit vector per lower-cased word."""
    rng = np.random.default_rng(zlib.crc32(word.lower().encode()))
    v = rng.normal(size=dim)
    return (v / np.linalg.norm(v)).astype(np.float32)


def hash_embed(words) -> np.ndarray:
    """Words -> (N, 32) embeddings, each word's alone (the `embed` the library builders and generator take)."""
    return np.stack([word_embedding(w) for w in words]) if len(words) else np.zeros((0, EMBED_DIM), np.float32)


def tiny_lifter(corpus, val_fraction: float = 0.3, seed: int = 0, **params):
    """A frame lifter trained on the 3D of a corpus artifact (its clips split by group, `val_fraction` for
    validation), TINY_LIFTER's parameters unless `params` say otherwise -> (lifter, history)."""
    from tgt_dataset.lifting.data import read_motion_corpus, split_clips
    from tgt_dataset.lifting.train import TrainParams, train_lifter

    train, val = split_clips(read_motion_corpus(corpus), val_fraction, seed)
    return train_lifter(train, val, TrainParams(**{**TINY_LIFTER, **params}), progress=False)


@contextmanager
def one_torch_thread():
    """Torch on one thread for the block (tiny networks on a shared 2-core machine run several times faster so)."""
    import torch

    n = torch.get_num_threads()
    torch.set_num_threads(1)
    try:
        yield
    finally:
        torch.set_num_threads(n)
