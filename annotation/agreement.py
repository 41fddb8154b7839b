"""Inter-annotator agreement: Fleiss' kappa and Krippendorff's alpha (nominal), overall, per type and per
worker. Inputs are per-item label counts (n_items, K) or observation triplets, as in aggregate.py.

Items rated by fewer than two workers carry no agreement information and are skipped. Fleiss' kappa is
defined for a fixed number of raters; with varying numbers we average the per-item agreement P_i over items
and take the category shares over all their ratings (the usual generalisation). Krippendorff's alpha
handles varying numbers and missing ratings natively (coincidence matrix, nominal distance).
"""

from __future__ import annotations

import numpy as np

from .aggregate import vote_counts


def _pairable(counts: np.ndarray) -> np.ndarray:
    counts = np.asarray(counts, dtype=float)
    return counts[counts.sum(axis=1) >= 2]


def fleiss_kappa(counts) -> float:
    """Fleiss' kappa from an (n_items, K) matrix of how many raters gave each category."""
    c = _pairable(counts)
    if not len(c):
        return float("nan")
    n = c.sum(axis=1)
    p_i = ((c * c).sum(axis=1) - n) / (n * (n - 1))
    p_k = c.sum(axis=0) / n.sum()
    p_bar, p_e = p_i.mean(), (p_k * p_k).sum()
    return float((p_bar - p_e) / (1 - p_e)) if p_e < 1 else float("nan")


def fleiss_kappa_per_category(counts) -> np.ndarray:
    """Fleiss (1971) kappa for each category k against the rest: 1 - sum n_ik (n_i - n_ik) /
    (sum n_i (n_i - 1) p_k q_k)."""
    c = _pairable(counts)
    k = np.asarray(counts).shape[1]
    if not len(c):
        return np.full(k, np.nan)
    n = c.sum(axis=1)
    p_k = c.sum(axis=0) / n.sum()
    num = (c * (n[:, None] - c)).sum(axis=0)
    den = (n * (n - 1)).sum() * p_k * (1 - p_k)
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.where(den > 0, 1 - num / den, np.nan)


def krippendorff_alpha_nominal(counts) -> float:
    """Krippendorff's alpha (nominal) from an (n_items, K) count matrix (a unit's missing ratings simply
    do not appear in its counts)."""
    c = _pairable(counts)
    if not len(c):
        return float("nan")
    m = c.sum(axis=1)
    # coincidences within units: o_ck = sum_u n_uc (n_uk - [c == k]) / (m_u - 1)
    o = np.einsum("uc,uk->ck", c / (m - 1)[:, None], c)
    o[np.diag_indices_from(o)] -= (c / (m - 1)[:, None]).sum(axis=0)
    n_c = o.sum(axis=1)
    n = n_c.sum()
    observed = o.sum() - np.trace(o)
    expected = (n_c.sum() ** 2 - (n_c * n_c).sum()) / (n - 1)
    return float(1 - observed / expected) if expected > 0 else float("nan")


def krippendorff_alpha_per_category(counts) -> np.ndarray:
    """Alpha of each category against the rest (the counts collapsed to [k, not k])."""
    c = np.asarray(counts, dtype=float)
    n = c.sum(axis=1, keepdims=True)
    return np.array([krippendorff_alpha_nominal(np.hstack([c[:, [k]], n - c[:, [k]]])) for k in range(c.shape[1])])


def cohen_kappa(a, b, n_classes: int) -> float:
    """Cohen's kappa between two label vectors (codes 0..K-1; pairs with a negative code are ignored)."""
    a, b = np.asarray(a), np.asarray(b)
    ok = (a >= 0) & (b >= 0)
    a, b = a[ok], b[ok]
    if not len(a):
        return float("nan")
    table = np.bincount(a * n_classes + b, minlength=n_classes * n_classes).reshape(n_classes, n_classes)
    table = table / table.sum()
    po, pe = np.trace(table), (table.sum(axis=0) * table.sum(axis=1)).sum()
    return float((po - pe) / (1 - pe)) if pe < 1 else float("nan")


def per_worker_agreement(item, worker, label, consensus, n_items: int, n_workers: int, n_classes: int) -> dict:
    """Per worker: judgements, share agreeing with the consensus label, Cohen's kappa against the consensus,
    and the share of co-workers on the same items who gave the same label (pairwise agreement)."""
    item, worker, label = (np.asarray(a, dtype=np.int64) for a in (item, worker, label))
    consensus = np.asarray(consensus, dtype=np.int64)
    counts = vote_counts(item, label, n_items, n_classes)
    n_i = counts.sum(axis=1)
    others = n_i[item] - 1
    same = counts[item, label] - 1
    n_obs = np.bincount(worker, minlength=n_workers)
    agree = (consensus[item] == label).astype(float)
    with np.errstate(invalid="ignore", divide="ignore"):
        consensus_share = np.bincount(worker, weights=agree, minlength=n_workers) / n_obs
        has_peer = others > 0
        pair_num = np.bincount(worker[has_peer], weights=same[has_peer] / others[has_peer], minlength=n_workers)
        pair_den = np.bincount(worker[has_peer], minlength=n_workers)
        pairwise = pair_num / pair_den
    kappas = np.full(n_workers, np.nan)
    order = np.argsort(worker, kind="stable")
    bounds = np.searchsorted(worker[order], np.arange(n_workers + 1))
    for j in range(n_workers):
        sel = order[bounds[j]:bounds[j + 1]]
        if len(sel):
            kappas[j] = cohen_kappa(label[sel], consensus[item[sel]], n_classes)
    return {"n": n_obs, "consensus_agreement": consensus_share, "cohen_kappa": kappas,
            "pairwise_agreement": pairwise}


def agreement_report(item, worker, label, consensus, n_items: int, n_workers: int, labels: list[str],
                     worker_names: list[str]) -> dict:
    """Everything above as a JSON-ready dict: overall, per type, per worker."""
    k = len(labels)
    counts = vote_counts(np.asarray(item, dtype=np.int64), np.asarray(label, dtype=np.int64), n_items, k)
    pk = fleiss_kappa_per_category(counts)
    pa = krippendorff_alpha_per_category(counts)
    pw = per_worker_agreement(item, worker, label, consensus, n_items, n_workers, k)
    multi = counts.sum(axis=1) >= 2
    return {
        "items": int(n_items), "items_with_2plus": int(multi.sum()), "judgements": int(len(np.asarray(item))),
        "fleiss_kappa": _f(fleiss_kappa(counts)), "krippendorff_alpha": _f(krippendorff_alpha_nominal(counts)),
        "per_type": {lab: {"fleiss_kappa": _f(pk[i]), "krippendorff_alpha": _f(pa[i]),
                           "share": _f(counts[:, i].sum() / max(counts.sum(), 1))} for i, lab in enumerate(labels)},
        "per_worker": {worker_names[j]: {"n": int(pw["n"][j]), "consensus_agreement": _f(pw["consensus_agreement"][j]),
                                         "cohen_kappa": _f(pw["cohen_kappa"][j]),
                                         "pairwise_agreement": _f(pw["pairwise_agreement"][j])}
                       for j in range(n_workers) if pw["n"][j] > 0},
    }


def _f(x) -> float | None:
    x = float(x)
    return None if not np.isfinite(x) else round(x, 6)
