"""Seeded random streams and ids. Every stream is a pure function of (seed, names...), so any talk, speaker or
worker can be regenerated alone (in any process) and gives the same numbers."""

from __future__ import annotations

import hashlib

import numpy as np

_ALPHABET = "0123456789ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz"


def _key(*parts) -> list[int]:
    h = hashlib.sha256("\x1f".join(str(p) for p in parts).encode()).digest()
    return [int.from_bytes(h[i:i + 4], "little") for i in range(0, 32, 4)]


def stream(seed: int, *names) -> np.random.Generator:
    """An independent generator for (seed, *names)."""
    return np.random.default_rng(np.random.SeedSequence(_key(int(seed), *names)))


def token(seed: int, *names, length: int = 11, alphabet: str = _ALPHABET) -> str:
    """A deterministic id string (YouTube-like by default: 11 characters of [0-9A-Za-z])."""
    h = hashlib.sha256(("id\x1f" + "\x1f".join(str(p) for p in (seed, *names))).encode()).digest()
    n = int.from_bytes(h, "big")
    out = []
    for _ in range(length):
        n, r = divmod(n, len(alphabet))
        out.append(alphabet[r])
    return "".join(out)
