"""The paper's test on parallel ratings: the repeated-measures ANOVA against statsmodels' AnovaRM, the
Greenhouse-Geisser epsilon against its definition on orthonormal contrasts, Tukey's HSD against the paired
t-test it reduces to for two systems, and `analyze_parallel(test=anova_tukey)` ranking by it."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest
from scipy import stats

from evaluation.study.analysis import analyze_parallel
from evaluation.study.anova import rm_anova, tukey_hsd


def _subjects(n, means, sd_subject=6.0, sd=9.0, seed=0):
    rng = np.random.default_rng(seed)
    return np.asarray(means, float)[None] + rng.normal(0, sd_subject, (n, 1)) + rng.normal(0, sd, (n, len(means)))


def test_rm_anova_equals_statsmodels():
    from statsmodels.stats.anova import AnovaRM

    x = _subjects(14, [60, 55, 52, 40], seed=1)
    long = pd.DataFrame([{"rater": i, "system": f"s{j}", "rating": x[i, j]} for i in range(14) for j in range(4)])
    want = AnovaRM(long, "rating", "rater", within=["system"]).fit().anova_table.iloc[0]
    got = rm_anova(x)
    assert got["F"] == pytest.approx(want["F Value"], rel=1e-9)
    assert (got["df_systems"], got["df_error"]) == (int(want["Num DF"]), int(want["Den DF"]))
    assert got["p"] == pytest.approx(want["Pr > F"], rel=1e-9)


def test_greenhouse_geisser_epsilon_on_orthonormal_contrasts():
    x = _subjects(20, [50, 50, 50, 50, 50], seed=2) * np.array([1, 1, 3, 0.5, 1])  # unequal variances
    k = x.shape[1]
    q, _ = np.linalg.qr(np.vstack([np.ones(k), np.eye(k)[:-1]]).T)  # first column along ones
    c = q[:, 1:].T  # (k-1, k) orthonormal contrasts
    m = c @ np.cov(x, rowvar=False) @ c.T
    want = np.trace(m) ** 2 / ((k - 1) * np.trace(m @ m))
    got = rm_anova(x)
    assert got["epsilon_gg"] == pytest.approx(want, rel=1e-9) and got["epsilon_gg"] < 0.9
    assert got["p_gg"] >= got["p"]


def test_tukey_for_two_systems_is_the_paired_t_test():
    x = _subjects(25, [55, 50], seed=3)
    t = tukey_hsd(x, rm_anova(x), 0.05)[0]
    want = stats.ttest_rel(x[:, 0], x[:, 1])
    assert t["q"] == pytest.approx(np.sqrt(2) * abs(want.statistic), rel=1e-9)
    assert t["p"] == pytest.approx(want.pvalue, rel=1e-6)
    # the interval excludes 0 exactly when p < alpha
    assert (t["ci_low"] > 0 or t["ci_high"] < 0) == (t["p"] < 0.05)


def test_analyze_parallel_ranks_by_the_papers_test_when_asked():
    rng = np.random.default_rng(4)
    rows = []
    for w in range(24):
        bias = rng.normal(0, 8)
        for pg in range(4):
            for s, mu in (("truth", 72), ("ours", 60), ("random", 58), ("robot", 40)):
                rows.append((f"a{w}", f"w{w}", f"p{pg}", "rating", f"{s}{pg}", s, "system",
                             float(mu + bias + rng.normal(0, 10)), ""))
    ratings = pd.DataFrame(rows, columns=["assignment", "worker", "page", "page_kind", "stimulus", "system", "kind",
                                          "rating", "choice"])
    systems = ["robot", "random", "ours", "truth"]
    res = analyze_parallel(ratings, systems, 0.05, 300, 0, test="anova_tukey")
    at = res["anova_tukey"]
    assert at["raters"] == 24 and at["anova"]["p"] < 1e-6
    pairs = {(t["a"], t["b"]): t for t in at["tukey"]}
    assert pairs[("robot", "truth")]["significant"] and pairs[("robot", "truth")]["winner"] == "truth"
    assert not pairs[("random", "ours")]["significant"]  # 2 points apart
    assert res["ranking"][0] == "truth" and res["ranking"][-1] == "robot"
    assert res["beats"] == at["beats"] and res["test"] == "anova_tukey"
    with pytest.raises(ValueError, match="test must be one of"):
        analyze_parallel(ratings, systems, 0.05, 300, 0, test="anova")
