"""The embedded synthetic TED-like corpus (`tgt synth`, docs/synth.md)."""

from .stage import make_synth_corpus

__all__ = ["make_synth_corpus"]
