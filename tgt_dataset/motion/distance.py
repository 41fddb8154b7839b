"""Labanotation distance between scores (the authors' later code), vectorised for one-against-many queries.

Each of the 26 (direction, level) states is a unit vector in the body frame (elevation High +45, Normal 0,
Low -45 degrees at the direction's azimuth; Place High straight up, Place Low straight down; Place Normal, only
seen in hand-made files, counts as Place Low). Joint cost (1 - cos) / 2 in [0, 1]. A gesture's cost sums the
left and right wrist costs over aligned keyframes; when the keyframe counts differ, keyframes of the longer
score are dropped to find the cheapest order-preserving alignment and each dropped one adds 0.1.
"""

from __future__ import annotations

import numpy as np

from .laban import DIRECTIONS, LIMBS, N_STATES

DROP_PENALTY = 0.1
WRISTS = (LIMBS.index("right wrist"), LIMBS.index("left wrist"))


def _state_vectors() -> np.ndarray:
    """(N_STATES + 1, 3) unit vectors (forward, left, up); row 0 is the unknown state (zero vector)."""
    out = np.zeros((N_STATES + 1, 3))
    for d in range(len(DIRECTIONS)):
        az = np.radians(45.0 * d)  # Forward 0, Left Forward 45, ... counter-clockwise seen from above
        for lv, el in enumerate((45.0, 0.0, -45.0)):
            e = np.radians(el)
            out[1 + d * 3 + lv] = (np.cos(e) * np.cos(az), np.cos(e) * np.sin(az), np.sin(e))
    out[1 + 24] = (0, 0, 1)  # Place High
    out[1 + 25] = (0, 0, -1)  # Place Low
    out[1 + 26] = (0, 0, -1)  # Place Normal, as Place Low
    return out


STATE_VECTORS = _state_vectors()
# (1 - cos) / 2 between every pair of states; an unknown state costs 0.5 against anything.
COST = np.clip((1.0 - STATE_VECTORS @ STATE_VECTORS.T) / 2.0, 0.0, 1.0)
COST[np.isclose(COST, 0.0, atol=1e-12)] = 0.0  # a state against itself (or its alias) costs exactly 0
COST[0, :] = COST[:, 0] = 0.5


def _codes(score, limbs) -> np.ndarray:
    """Score or (K, 4) codes -> (K, L) indices into COST."""
    c = np.asarray(getattr(score, "limbs", score), dtype=np.int64).reshape(-1, len(LIMBS))
    return c[:, list(limbs)] + 1


def _align(long: np.ndarray, short: np.ndarray, drop_penalty: float) -> np.ndarray:
    """long (N, n, L), short (N, m, L) COST indices with n >= m -> (N,) best alignment cost + drops."""
    n_items, n, m = long.shape[0], long.shape[1], short.shape[1]
    cost = COST[long[:, :, None, :], short[:, None, :, :]].sum(axis=-1)  # (N, n, m)
    best = np.full((n_items, m + 1), np.inf)
    best[:, 0] = 0.0
    for i in range(n):  # best[:, j]: first j short keyframes matched within the first i + 1 long ones
        best[:, 1:] = np.minimum(best[:, 1:], best[:, :-1] + cost[:, i])
    return best[:, m] + drop_penalty * (n - m)


def laban_distance(a, b, limbs=WRISTS, drop_penalty: float = DROP_PENALTY) -> float:
    """Distance between two scores (Score objects or (K, 4) state codes)."""
    ca, cb = _codes(a, limbs), _codes(b, limbs)
    if ca.shape[0] < cb.shape[0]:
        ca, cb = cb, ca
    return float(_align(ca[None], cb[None], drop_penalty)[0])


class ScoreBank:
    """Many scores packed by keyframe count, for fast one-against-many distance queries."""

    def __init__(self, scores, limbs=WRISTS):
        self.limbs = tuple(limbs)
        codes = [_codes(s, self.limbs) for s in scores]
        self.size = len(codes)
        lengths = np.array([c.shape[0] for c in codes], dtype=np.int64)
        self.groups = {}  # keyframe count -> (positions in the bank (N_k,), codes (N_k, k, L))
        for k in np.unique(lengths):
            idx = np.flatnonzero(lengths == k)
            stacked = np.stack([codes[i] for i in idx]).reshape(idx.shape[0], int(k), len(self.limbs))
            self.groups[int(k)] = (idx, stacked)

    def __len__(self) -> int:
        return self.size

    def distances(self, query, drop_penalty: float = DROP_PENALTY) -> np.ndarray:
        """(N,) distances from `query` (a Score or (K, 4) codes) to every score in the bank, in bank order."""
        q = _codes(query, self.limbs)
        out = np.empty(self.size)
        for k, (idx, codes) in self.groups.items():
            qq = np.broadcast_to(q[None], (idx.shape[0],) + q.shape)
            out[idx] = _align(codes, qq, drop_penalty) if k >= q.shape[0] else _align(qq, codes, drop_penalty)
        return out

    def nearest(self, query, drop_penalty: float = DROP_PENALTY) -> tuple[int, float]:
        """(bank position, distance) of the closest score (ties: the first)."""
        d = self.distances(query, drop_penalty)
        i = int(np.argmin(d))
        return i, float(d[i])
