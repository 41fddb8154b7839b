"""Agglomerative (Ward) clustering of gesture features, the number of clusters by the silhouette criterion,
and agreement with known concepts (purity, adjusted Rand index, NMI)."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from scipy.cluster.hierarchy import fcluster, linkage
from scipy.spatial.distance import pdist, squareform
from sklearn.metrics import adjusted_rand_score, normalized_mutual_info_score, silhouette_score


@dataclass(frozen=True)
class Clustering:
    labels: np.ndarray  # (n,) int64 cluster of each item, 0..k-1, numbered by decreasing size
    k: int
    criterion: str  # "silhouette" or "fixed"
    scores: dict = field(default_factory=dict)  # k -> silhouette, for every k tried
    medoids: np.ndarray | None = None  # (k,) item index nearest each cluster's centroid
    tree: np.ndarray | None = None  # the Ward linkage, to cut at other k


def ward_tree(features: np.ndarray) -> np.ndarray:
    """Ward linkage matrix of the rows (Euclidean)."""
    x = np.asarray(features, dtype=np.float64)
    if x.shape[0] < 2:
        raise ValueError(f"clustering needs at least 2 gestures, got {x.shape[0]}")
    return linkage(x, method="ward")


def cut(tree: np.ndarray, k: int) -> np.ndarray:
    """Labels 0..k'-1 (k' <= k where ties merge) from cutting the tree into k clusters, largest cluster first."""
    raw = fcluster(tree, t=k, criterion="maxclust")
    return relabel_by_size(raw)


def relabel_by_size(labels: np.ndarray) -> np.ndarray:
    values, counts = np.unique(labels, return_counts=True)
    order = values[np.lexsort((values, -counts))]
    mapping = {v: i for i, v in enumerate(order)}
    return np.array([mapping[v] for v in labels], dtype=np.int64)


def silhouette_by_k(features: np.ndarray, tree: np.ndarray, ks, sample: int = 3000, seed: int = 0) -> dict:
    """Silhouette (Euclidean) of each cut; on a seeded subsample of at most `sample` items for speed."""
    x = np.asarray(features, dtype=np.float64)
    n = x.shape[0]
    rng = np.random.default_rng(seed)
    idx = np.sort(rng.choice(n, size=sample, replace=False)) if n > sample else np.arange(n)
    dist = squareform(pdist(x[idx]))
    out = {}
    for k in ks:
        if not 2 <= k < n:
            continue
        lab = cut(tree, k)[idx]
        if len(np.unique(lab)) < 2 or len(np.unique(lab)) >= len(idx):
            continue
        out[int(k)] = float(silhouette_score(dist, lab, metric="precomputed"))
    return out


def medoids(features: np.ndarray, labels: np.ndarray) -> np.ndarray:
    """For each cluster, the member nearest the cluster's mean feature."""
    x = np.asarray(features, dtype=np.float64)
    out = []
    for c in range(int(labels.max()) + 1):
        members = np.flatnonzero(labels == c)
        centre = x[members].mean(axis=0)
        out.append(members[int(np.argmin(((x[members] - centre) ** 2).sum(axis=1)))])
    return np.array(out, dtype=np.int64)


def cluster_gestures(features: np.ndarray, k: int | None = None, k_range: tuple[int, int] = (10, 60),
                     sample: int = 3000, seed: int = 0) -> Clustering:
    """Ward clustering; k fixed when given, else the k in k_range (inclusive) of highest silhouette."""
    n = features.shape[0]
    if n == 1:
        return Clustering(labels=np.zeros(1, dtype=np.int64), k=1, criterion="single", scores={},
                          medoids=np.zeros(1, dtype=np.int64), tree=None)
    tree = ward_tree(features)
    if k is not None:
        labels = cut(tree, min(int(k), n))
        scores = silhouette_by_k(features, tree, [int(labels.max()) + 1], sample, seed)
        criterion = "fixed"
    else:
        lo, hi = int(k_range[0]), int(k_range[1])
        scores = silhouette_by_k(features, tree, range(max(2, lo), min(hi, n - 1) + 1), sample, seed)
        if not scores:  # too few gestures for the range: fall back to the largest k that can be scored
            scores = silhouette_by_k(features, tree, range(2, n), sample, seed)
        if not scores:
            labels = np.zeros(n, dtype=np.int64)
            return Clustering(labels=labels, k=1, criterion="single", scores={}, medoids=medoids(features, labels),
                              tree=tree)
        best = max(scores, key=lambda kk: (scores[kk], -kk))
        labels = cut(tree, best)
        criterion = "silhouette"
    return Clustering(labels=labels, k=int(labels.max()) + 1, criterion=criterion, scores=scores,
                      medoids=medoids(features, labels), tree=tree)


def purity(labels, truth) -> float:
    """Fraction of items whose cluster's most common true label is their own."""
    labels = np.asarray(labels)
    truth = np.asarray(truth)
    if labels.size == 0:
        return float("nan")
    total = 0
    for c in np.unique(labels):
        _, counts = np.unique(truth[labels == c], return_counts=True)
        total += counts.max()
    return float(total / labels.size)


def agreement(labels, truth) -> dict:
    """purity, inverse purity (how whole each true concept stays), ARI and NMI against known labels."""
    return {"purity": purity(labels, truth), "inverse_purity": purity(truth, labels),
            "ari": float(adjusted_rand_score(truth, labels)),
            "nmi": float(normalized_mutual_info_score(truth, labels))}
