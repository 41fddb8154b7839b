"""Labanotation distance: properties and the one-against-many bank."""

import numpy as np
import pytest

from tgt_dataset.motion.distance import COST, STATE_VECTORS, ScoreBank, laban_distance
from tgt_dataset.motion.laban import LIMBS, state_code
from tgt_dataset.motion.scores import Score


def rand_codes(rng, k):
    return rng.integers(0, 26, size=(k, 4))


def brute(a, b, drop=0.1):
    """Every order-preserving choice of kept keyframes of the longer score (small k only)."""
    from itertools import combinations
    w = [LIMBS.index("right wrist"), LIMBS.index("left wrist")]
    if len(a) < len(b):
        a, b = b, a
    best = min(sum(COST[a[i, j] + 1, b[n, j] + 1] for n, i in enumerate(keep) for j in w)
               for keep in combinations(range(len(a)), len(b)))
    return best + drop * (len(a) - len(b))


def test_state_vectors_and_costs():
    n = np.linalg.norm(STATE_VECTORS[1:], axis=1)
    np.testing.assert_allclose(n, 1.0)
    up, down = state_code("Place", "High") + 1, state_code("Place", "Low") + 1
    fwd, back = state_code("Forward", "Normal") + 1, state_code("Backward", "Normal") + 1
    assert COST[up, down] == pytest.approx(1.0) and COST[fwd, back] == pytest.approx(1.0)
    assert COST[fwd, up] == pytest.approx(0.5)
    assert COST[state_code("Forward", "High") + 1, up] == pytest.approx((1 - np.cos(np.pi / 4)) / 2)
    assert np.allclose(np.diag(COST)[1:], 0) and np.allclose(COST, COST.T)


@pytest.mark.parametrize("seed", range(10))
def test_matches_brute_force_and_is_symmetric(seed):
    rng = np.random.default_rng(seed)
    a, b = rand_codes(rng, int(rng.integers(1, 7))), rand_codes(rng, int(rng.integers(1, 7)))
    d = laban_distance(a, b)
    assert d == pytest.approx(brute(a, b))
    assert d == pytest.approx(laban_distance(b, a))
    assert laban_distance(a, a) == 0


def test_penalty_per_dropped_keyframe():
    rng = np.random.default_rng(5)
    a = rand_codes(rng, 4)
    longer = np.concatenate([a[:2], rand_codes(rng, 3), a[2:]])  # three extra keyframes in the middle
    assert laban_distance(a, longer) == pytest.approx(0.3)
    assert laban_distance(a, longer, drop_penalty=0.0) == 0


def test_only_wrists_count_by_default():
    a = np.zeros((2, 4), dtype=int)
    b = a.copy()
    b[:, LIMBS.index("right elbow")] = 12
    assert laban_distance(a, b) == 0
    assert laban_distance(a, b, limbs=range(4)) > 0


def test_bank_matches_pairwise():
    rng = np.random.default_rng(7)
    scores = [Score.from_states(f"s{i}", np.arange(k) * 100.0, rand_codes(rng, k))
              for i, k in enumerate(rng.integers(1, 12, size=200))]
    bank = ScoreBank(scores)
    q = rand_codes(rng, 5)
    d = bank.distances(q)
    np.testing.assert_allclose(d, [laban_distance(q, s) for s in scores])
    i, best = bank.nearest(scores[17])
    assert best == 0 and laban_distance(scores[i], scores[17]) == 0
    assert len(bank) == 200
