"""Majority vote, Dawid-Skene and one-coin on hand-made and simulated crowds with known answers."""

from __future__ import annotations

import numpy as np
import pytest

from annotation.aggregate import METHODS, aggregate, dawid_skene, encode, majority_vote, one_coin, vote_counts
from annotation.evaluate import reliability_recovery
from annotation.simulate import random_confusions, simulate_labels
from tgt_dataset.errors import TgtError


def test_majority_vote_counts_ties_and_unobserved():
    item = [0, 0, 0, 1, 1, 2, 2]
    worker = [0, 1, 2, 0, 1, 0, 1]
    label = [1, 1, 0, 0, 1, 2, 2]
    agg = majority_vote(item, worker, label, n_items=4, n_workers=3, n_classes=3)
    assert agg.labels[0] == 1 and agg.labels[2] == 2 and agg.labels[3] == -1
    assert agg.labels[1] in (0, 1)  # a 1-1 tie
    np.testing.assert_allclose(agg.posterior[0], [1 / 3, 2 / 3, 0])
    assert agg.n_observations.tolist() == [3, 2, 2, 0]
    assert np.isnan(agg.confidence[3])
    # ties are broken at random by seed, not always towards the first class
    picks = {majority_vote([0, 0], [0, 1], [0, 1], 1, 2, 2, seed=s).labels[0] for s in range(20)}
    assert picks == {0, 1}


def test_dawid_skene_trusts_the_reliable_worker():
    # Workers 0 and 1 agree with each other on items 0-29 (truth = their label); worker 2 always says 0.
    rng = np.random.default_rng(0)
    truth = rng.integers(0, 3, 30)
    item, worker, label = [], [], []
    for i, t in enumerate(truth):
        item += [i, i, i]
        worker += [0, 1, 2]
        label += [t, t, 0]
    # Item 30: worker 0 says 2, worker 2 says 0, worker 1 absent: only the learnt reliabilities can decide.
    item += [30, 30]
    worker += [0, 2]
    label += [2, 0]
    ds = dawid_skene(item, worker, label, 31, 3, 3)
    assert (ds.labels[:30] == truth).all()
    assert ds.labels[30] == 2
    assert ds.worker_accuracy[0] > 0.8 and ds.worker_accuracy[2] < 0.6
    assert ds.converged and ds.n_iter < 100
    np.testing.assert_allclose(ds.confusion.sum(axis=2), 1.0)
    np.testing.assert_allclose(ds.posterior.sum(axis=1), 1.0)


@pytest.mark.parametrize("spammers", [0.0, 0.3])
def test_em_beats_majority_and_recovers_reliabilities(spammers):
    rng = np.random.default_rng(1)
    n_items, n_workers = 3000, 40
    conf = random_confusions(n_workers, 3, rng, accuracy=(0.55, 0.95), spammers=spammers)
    truth = rng.choice(3, n_items, p=[0.48, 0.30, 0.22])
    item, worker, label = simulate_labels(truth, conf, (3, 5), rng)
    acc = {m: float((aggregate(m, item, worker, label, n_items, n_workers, 3).labels == truth).mean()) for m in METHODS}
    assert acc["dawid_skene"] >= acc["majority"] + (0.03 if spammers else 0.005)
    assert acc["one_coin"] >= acc["majority"]
    rec = reliability_recovery(dawid_skene(item, worker, label, n_items, n_workers, 3).confusion, conf)
    assert rec["accuracy_correlation"] > (0.9 if spammers else 0.6)
    assert rec["accuracy_mae"] < 0.08


def test_one_coin_accuracy_estimates():
    rng = np.random.default_rng(2)
    acc_true = np.array([0.95, 0.9, 0.8, 0.7, 0.6, 0.34])
    conf = np.stack([np.full((3, 3), (1 - a) / 2) + np.eye(3) * (a - (1 - a) / 2) for a in acc_true])
    truth = rng.integers(0, 3, 2000)
    item, worker, label = simulate_labels(truth, conf, 4, rng)
    oc = one_coin(item, worker, label, 2000, 6, 3)
    np.testing.assert_allclose(oc.worker_accuracy, acc_true, atol=0.05)
    assert np.allclose(oc.confusion[0].diagonal(), oc.worker_accuracy[0])


def test_labels_do_not_depend_on_code_order():
    rng = np.random.default_rng(3)
    conf = random_confusions(10, 3, rng)
    truth = rng.integers(0, 3, 500)
    item, worker, label = simulate_labels(truth, conf, 3, rng)
    a = dawid_skene(item, worker, label, 500, 10, 3)
    perm = np.array([2, 0, 1])  # relabel classes
    b = dawid_skene(item, worker, perm[label], 500, 10, 3)
    assert (perm[a.labels] == b.labels).mean() > 0.99


def test_bad_codes_are_refused():
    with pytest.raises(TgtError, match="label codes"):
        majority_vote([0], [0], [3], 1, 1, 3)
    with pytest.raises(TgtError, match="equal lengths"):
        dawid_skene([0, 1], [0], [0], 2, 1, 2)
    with pytest.raises(TgtError, match="unknown aggregation method"):
        aggregate("mace", [0], [0], [0], 1, 1, 2)


def test_encode_and_vote_counts():
    codes, book = encode(["b", "a", "b", "c"])
    assert codes.tolist() == [0, 1, 0, 2] and book == ["b", "a", "c"]
    np.testing.assert_array_equal(vote_counts(np.array([0, 0, 1]), np.array([1, 1, 0]), 2, 2), [[0, 2], [1, 0]])


def test_ted_scale_converges_and_beats_majority():
    # Speed at this scale is measured in benchmarks/bench_aggregate.py, not asserted here.
    rng = np.random.default_rng(4)
    n, w = 13714, 120
    conf = random_confusions(w, 3, rng)
    truth = rng.choice(3, n, p=[0.48, 0.30, 0.22])
    item, worker, label = simulate_labels(truth, conf, (3, 5), rng)
    ds = dawid_skene(item, worker, label, n, w, 3)
    mv = majority_vote(item, worker, label, n, w, 3)
    assert ds.converged and ds.n_iter < 100
    assert np.mean(ds.labels == truth) >= np.mean(mv.labels == truth)
