"""Agreement statistics against published worked examples and limiting cases."""

from __future__ import annotations

import numpy as np
import pytest

from annotation.agreement import (agreement_report, cohen_kappa, fleiss_kappa, fleiss_kappa_per_category,
                                  krippendorff_alpha_nominal, krippendorff_alpha_per_category, per_worker_agreement)

# Fleiss (1971) as reproduced on Wikipedia: 10 subjects, 14 raters, 5 categories; kappa = 0.210.
FLEISS = np.array([[0, 0, 0, 0, 14], [0, 2, 6, 4, 2], [0, 0, 3, 5, 6], [0, 3, 9, 2, 0], [2, 2, 8, 1, 1],
                   [7, 7, 0, 0, 0], [3, 2, 6, 3, 0], [2, 5, 3, 2, 2], [6, 5, 2, 1, 0], [0, 2, 2, 3, 7]])
# Krippendorff's reliability data: 4 coders, 12 units, missing values; nominal alpha = 0.743.
KRIPP = [[1, 2, 3, 3, 2, 1, 4, 1, 2, None, None, None],
         [1, 2, 3, 3, 2, 2, 4, 1, 2, 5, None, 3],
         [None, 3, 3, 3, 2, 3, 4, 2, 2, 5, 1, None],
         [1, 2, 3, 3, 2, 4, 4, 1, 2, 5, 1, None]]


def kripp_counts():
    c = np.zeros((12, 5))
    for coder in KRIPP:
        for u, v in enumerate(coder):
            if v is not None:
                c[u, v - 1] += 1
    return c


def alpha_by_pairs(counts) -> float:
    """Alpha written directly from its definition over pairable value pairs (an independent check)."""
    values, units = [], []
    for u, row in enumerate(counts):
        if row.sum() < 2:
            continue
        vals = np.repeat(np.arange(len(row)), row.astype(int))
        units.append(vals)
        values += list(vals)
    n = len(values)
    do = sum(sum(a != b for i, a in enumerate(v) for j, b in enumerate(v) if i != j) / (len(v) - 1) for v in units) / n
    values = np.array(values)
    de = sum((values[:, None] != values[None, :]).sum() for _ in [0]) / (n * (n - 1))
    return 1 - do / de


def test_fleiss_worked_example():
    assert fleiss_kappa(FLEISS) == pytest.approx(0.210, abs=5e-4)
    per = fleiss_kappa_per_category(FLEISS)
    # a category's kappa is the kappa of the table collapsed to [that category, the rest]
    for k in range(5):
        binary = np.stack([FLEISS[:, k], FLEISS.sum(axis=1) - FLEISS[:, k]], axis=1)
        assert per[k] == pytest.approx(fleiss_kappa(binary), abs=1e-12)


def test_krippendorff_worked_example_and_definition():
    c = kripp_counts()
    assert krippendorff_alpha_nominal(c) == pytest.approx(0.743, abs=5e-4)
    assert krippendorff_alpha_nominal(c) == pytest.approx(alpha_by_pairs(c), abs=1e-9)
    rng = np.random.default_rng(0)
    r = rng.integers(0, 3, size=(40, 3)).astype(float)
    assert krippendorff_alpha_nominal(r) == pytest.approx(alpha_by_pairs(r), abs=1e-9)


def test_limits():
    perfect = np.array([[3, 0, 0], [0, 3, 0], [0, 0, 3], [3, 0, 0]])
    assert fleiss_kappa(perfect) == pytest.approx(1.0)
    assert krippendorff_alpha_nominal(perfect) == pytest.approx(1.0)
    assert np.allclose(krippendorff_alpha_per_category(perfect), 1.0)
    assert np.isnan(fleiss_kappa(np.array([[1, 0], [0, 1]])))  # no item has two ratings
    rng = np.random.default_rng(1)
    noise = np.stack([np.bincount(rng.integers(0, 3, 5), minlength=3) for _ in range(3000)])
    assert abs(fleiss_kappa(noise)) < 0.03 and abs(krippendorff_alpha_nominal(noise)) < 0.03


def test_cohen_and_per_worker():
    assert cohen_kappa([0, 1, 2, 0], [0, 1, 2, 0], 3) == pytest.approx(1.0)
    assert cohen_kappa([0, 0, 1, 1], [0, 1, 0, 1], 2) == pytest.approx(0.0)
    item = np.array([0, 0, 0, 1, 1, 1])
    worker = np.array([0, 1, 2, 0, 1, 2])
    label = np.array([1, 1, 0, 2, 2, 2])
    pw = per_worker_agreement(item, worker, label, np.array([1, 2]), 2, 3, 3)
    assert pw["n"].tolist() == [2, 2, 2]
    np.testing.assert_allclose(pw["consensus_agreement"], [1.0, 1.0, 0.5])
    np.testing.assert_allclose(pw["pairwise_agreement"], [0.75, 0.75, 0.5])
    rep = agreement_report(item, worker, label, np.array([1, 2]), 2, 3, ["a", "b", "c"], ["w0", "w1", "w2"])
    assert set(rep["per_type"]) == {"a", "b", "c"} and rep["per_worker"]["w2"]["consensus_agreement"] == 0.5


def test_against_maintained_libraries_on_random_panels():
    """statsmodels' Fleiss kappa (a fixed number of raters) and the `krippendorff` package's nominal alpha (missing
    ratings) as oracles on random panels; ours is kept for what they do not compute (per type, per worker, varying
    panel sizes in kappa: docs/decisions/agreement-statistics.md)."""
    import krippendorff
    from statsmodels.stats.inter_rater import fleiss_kappa as sm_fleiss

    rng = np.random.default_rng(0)
    for _ in range(20):
        k, raters = int(rng.integers(2, 5)), int(rng.integers(2, 8))
        p = rng.dirichlet(np.ones(k) * 0.7, size=40)
        counts = np.stack([rng.multinomial(raters, pi) for pi in p])
        assert fleiss_kappa(counts) == pytest.approx(sm_fleiss(counts, method="fleiss"), abs=1e-12)
        labels = np.stack([rng.choice(k, size=40, p=pi) for pi in rng.dirichlet(np.ones(k), size=6)]).astype(float)
        labels[rng.random(labels.shape) < 0.3] = np.nan  # missing ratings
        c = np.zeros((40, k))
        for coder in labels:
            for u, v in enumerate(coder):
                if not np.isnan(v):
                    c[u, int(v)] += 1
        if (c.sum(1) >= 2).sum() < 2:
            continue
        want = krippendorff.alpha(reliability_data=labels, level_of_measurement="nominal")
        assert krippendorff_alpha_nominal(c) == pytest.approx(want, abs=1e-12)
