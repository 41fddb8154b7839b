import numpy as np
import pytest

from library_build.clustering import agreement, cluster_gestures, cut, purity, relabel_by_size, ward_tree


def blobs(k, per, dim=6, spread=0.05, seed=0):
    rng = np.random.default_rng(seed)
    centres = rng.normal(0, 1, (k, dim))
    x = np.concatenate([c + rng.normal(0, spread, (per, dim)) for c in centres])
    return x, np.repeat(np.arange(k), per)


def test_purity_by_hand():
    assert purity([0, 0, 0, 1, 1], ["a", "a", "b", "b", "b"]) == pytest.approx(4 / 5)
    assert purity([0, 1, 2, 3], ["a", "a", "b", "b"]) == 1.0  # purity alone rewards splitting...
    a = agreement([0, 1, 2, 3], ["a", "a", "b", "b"])
    assert a["inverse_purity"] == 0.5  # ... which inverse purity and ARI expose
    assert a["ari"] < 0.5


def test_silhouette_finds_the_true_number_of_clusters():
    x, truth = blobs(7, 20)
    cl = cluster_gestures(x, k=None, k_range=(2, 15))
    assert cl.criterion == "silhouette" and cl.k == 7
    assert purity(cl.labels, truth) == 1.0 and purity(truth, cl.labels) == 1.0
    assert set(cl.scores) == set(range(2, 16)) and max(cl.scores, key=cl.scores.get) == 7
    assert len(cl.medoids) == 7 and all(cl.labels[m] == c for c, m in enumerate(cl.medoids))


def test_fixed_k_and_size_order():
    x, _ = blobs(4, 10)
    cl = cluster_gestures(x, k=3)
    assert cl.criterion == "fixed" and cl.k == 3
    sizes = np.bincount(cl.labels)
    assert list(sizes) == sorted(sizes, reverse=True)
    assert relabel_by_size(np.array([5, 5, 2, 9, 9, 9])).tolist() == [1, 1, 2, 0, 0, 0]


def test_cut_is_deterministic():
    x, _ = blobs(5, 8, seed=3)
    tree = ward_tree(x)
    assert np.array_equal(cut(tree, 5), cut(ward_tree(x.copy()), 5))


def test_too_few_gestures():
    one = cluster_gestures(np.zeros((1, 4)))
    assert one.k == 1
    few = cluster_gestures(np.random.default_rng(0).normal(size=(4, 3)), k_range=(10, 60))
    assert 1 <= few.k <= 3
