"""The statistics: Holm, the paired Wilcoxon tests, and over many simulated studies that the analysis recovers the
true order and flags only true differences at about the stated error rate."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from evaluation.study.analysis import (analyze_pairwise, analyze_parallel, beats_matrix, bootstrap_median_ci, holm,
                                       simulated_parallel_studies, wilcoxon_pairs)
from evaluation.study.simulate import RaterParams


def test_holm_matches_the_definition():
    p = np.array([0.01, 0.04, 0.03, 0.005])
    # sorted 0.005, 0.01, 0.03, 0.04 -> 4x, 3x, 2x, 1x, running maximum
    expected = {3: 0.02, 0: 0.03, 2: 0.06, 1: 0.06}
    got = holm(p)
    for i, v in expected.items():
        assert got[i] == pytest.approx(v)
    batch = holm(np.stack([p, p[::-1]]))  # vectorised over studies
    assert np.allclose(batch[0], got) and np.allclose(batch[1], got[::-1])
    assert holm(np.array([0.5, np.nan]))[1] == 1.0


def test_wilcoxon_direction_and_beats():
    rng = np.random.default_rng(0)
    x = np.stack([rng.normal(60, 10, 200), rng.normal(50, 10, 200), rng.normal(50, 10, 200)], axis=1)
    pairs, p, d = wilcoxon_pairs(x)
    assert pairs == [(0, 1), (0, 2), (1, 2)]
    assert p[0] < 1e-6 and p[1] < 1e-6 and d[0] == 1 and d[1] == 1
    b = beats_matrix(3, pairs, holm(p), d, 0.05)
    assert b[0, 1] == 1 and b[1, 0] == -1 and b[0, 2] == 1
    assert b[1, 2] == 0  # equal systems


def test_bootstrap_ci_covers_the_median():
    rng = np.random.default_rng(1)
    med, lo, hi = bootstrap_median_ci(rng.normal(50, 10, 400), 1000, 0.05, rng)
    assert lo < med < hi and lo < 50 < hi and hi - lo < 5


def test_many_studies_recover_the_order_and_keep_the_error_rate():
    """300 studies of 4 systems (two of them equal), 20 raters x 8 pages each: the ranking of the distinct systems
    is recovered, true differences are found, and a false difference (between the equal pair) is flagged in about
    alpha of the studies (Holm controls the family-wise error at alpha; here the family is 6 pairs, 1 of them null)."""
    truth = np.array([70.0, 55.0, 45.0, 45.0])
    alpha = 0.05
    res = simulated_parallel_studies(300, truth, raters=20, items=8, params=RaterParams(), seed=7, alpha=alpha)
    beats = res["beats"]
    pairs = res["pairs"]
    null = [n for n, (i, j) in enumerate(pairs) if truth[i] == truth[j]]
    true = [n for n, (i, j) in enumerate(pairs) if truth[i] != truth[j]]
    false_pos = (res["p_holm"][:, null] < alpha).any(axis=1).mean()
    assert false_pos <= alpha + 0.035  # binomial sd of a 5% rate over 300 studies is 1.3%
    # the true differences (>= 10 points) are all found in nearly every study, always in the right direction
    for n in true:
        i, j = pairs[n]
        sign = np.sign(truth[i] - truth[j])
        assert (beats[:, i, j] == sign).mean() > 0.97
        assert (beats[:, i, j] == -sign).sum() == 0
    # a smaller difference (5 points) is found most of the time, and never the wrong way round
    res2 = simulated_parallel_studies(200, np.array([50.0, 45.0]), raters=20, items=8, params=RaterParams(),
                                      seed=8, alpha=alpha)
    assert (res2["beats"][:, 0, 1] == 1).mean() > 0.8 and (res2["beats"][:, 0, 1] == -1).sum() == 0


def test_error_rate_without_any_difference():
    """All systems equal: the family-wise false-positive rate is at most about alpha (and not 0: the test can fail)."""
    res = simulated_parallel_studies(400, np.full(4, 50.0), raters=16, items=6, params=RaterParams(), seed=11)
    fwer = (res["p_holm"] < 0.05).any(axis=1).mean()
    assert 0.005 < fwer <= 0.05 + 0.03


def _ratings(rows):
    return pd.DataFrame(rows, columns=["assignment", "page", "page_kind", "stimulus", "system", "kind", "rating",
                                       "choice"])


def test_analyze_parallel_on_a_table():
    rng = np.random.default_rng(3)
    rows = []
    for a in range(30):
        for pg in range(5):
            for s, mu in (("x", 70), ("y", 50), ("z", 50)):
                rows.append((f"a{a}", f"p{pg}", "rating", f"{s}{pg}", s, "system", float(mu + rng.normal(0, 8)), ""))
            rows.append((f"a{a}", f"p{pg}", "check", "c", "x", "given", 90.0, ""))  # check pages are left out
    res = analyze_parallel(_ratings(rows), ["y", "z", "x"], 0.05, 500, 0)
    assert res["ranking"][0] == "x"
    assert res["paired_observations"] == 150
    assert res["systems"]["x"]["n"] == 150
    t = {(r["a"], r["b"]): r for r in res["tests"]}
    assert t[("y", "x")]["significant"] and t[("y", "x")]["winner"] == "x"
    assert not t[("y", "z")]["significant"]


def test_analyze_pairwise_shares_and_binomial():
    rows = []
    for a in range(40):
        choice = "sA" if a < 28 else ("sB" if a < 34 else "none")
        rows += [(f"a{a}", "p0", "pair", "sA", "ours", "system", np.nan, choice),
                 (f"a{a}", "p0", "pair", "sB", "robot", "system", np.nan, choice)]
    res = analyze_pairwise(_ratings(rows), ["ours", "robot"], 0.05)
    r = res["pairs"][0]
    assert (r["prefer_a"], r["prefer_b"], r["no_preference"]) == (28, 6, 6)
    from scipy.stats import binomtest
    assert r["p"] == pytest.approx(binomtest(28, 34).pvalue)
    assert r["significant"] and r["winner"] == "ours" and res["ranking"] == ["ours", "robot"]
