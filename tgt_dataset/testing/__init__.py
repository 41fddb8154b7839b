"""Test helpers shipped with the package (like lhotse.testing.dummies): tiny corpora written by the real
corpus writer, tiny pose sequences and tiny models, deterministic from their seed. Nothing in the toolkit
imports them; tests do.

- dummies: tiny_corpus (an artifact), tiny_corpus_data (its contents), with_streams, write_corpus_artifact,
  tiny_words and the words that decide a gesture's type;
- poses: typed gestures (pose_arms and the per-type motions), smooth gesturing (gesture_motion), body25_view;
- models: hash_embed (a context-free word embedder), tiny_lifter (a small lifter trained in seconds),
  one_torch_thread (torch on one thread for a block);
- audio: tone_bursts (speech-like bursts at known times, so their audio keyframes are known).
"""

from .dummies import (CONCEPT_WORDS, LIBRARY_CORPUS, tiny_corpus, tiny_corpus_data, tiny_words, with_streams,
                      write_corpus_artifact)
from .models import TINY_LIFTER, hash_embed, one_torch_thread, tiny_lifter
from .poses import body25_view, gesture_motion, pose_arms

__all__ = ["CONCEPT_WORDS", "LIBRARY_CORPUS", "tiny_corpus", "tiny_corpus_data", "tiny_words", "with_streams",
           "write_corpus_artifact", "TINY_LIFTER", "hash_embed", "one_torch_thread", "tiny_lifter", "body25_view",
           "gesture_motion", "pose_arms"]
