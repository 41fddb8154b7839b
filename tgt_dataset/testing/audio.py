"""Tiny speech-like audio for tests: tone bursts at known times, so their audio keyframes are known."""

from __future__ import annotations

import numpy as np

SR = 16000


def tone_bursts(centres, dur: float = 4.0, width: float = 0.2, amp: float = 0.3, seed: int = 0, sr: int = SR):
    """(dur * sr,) float32: Hann-shaped 220 Hz tone bursts centred at `centres` (s) over faint noise."""
    rng = np.random.default_rng(seed)
    t = np.arange(int(dur * sr)) / sr
    x = 1e-5 * rng.standard_normal(len(t))  # ~0 dB: below the 20 dB gate, like a quiet room
    n = int(width * sr)
    for c in centres:
        i = int((c - width / 2) * sr)
        x[i:i + n] += amp * np.hanning(n) * np.sin(2 * np.pi * 220 * t[i:i + n])
    return x.astype(np.float32)
