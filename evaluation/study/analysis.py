"""`tgt study analyze`: the statistics of a rating study (docs/study.md).

parallel: per system the median rating with a percentile-bootstrap confidence interval; pairwise two-sided
Wilcoxon signed-rank tests on the paired ratings (the two systems' ratings by one rater on one page), Holm-Bonferroni
corrected over all pairs (family-wise error <= alpha); the matrix of which system beats which (significant, and
the signed ranks say which way). pairwise: per pair the preference shares and a two-sided binomial test of the
decided answers ("no preference" left out), Holm-corrected. Both: the mean arm angular velocity of each stimulus
against its mean rating (or win share), with Pearson and Spearman correlations. The ranking orders systems by
significant wins minus losses, ties by median (parallel) or win share (pairwise).

Every statistic is vectorised over leading axes, so the many-study check (tests/study) runs in seconds.
"""

from __future__ import annotations

from itertools import combinations

import numpy as np
import pandas as pd
from scipy import stats


def holm(p: np.ndarray) -> np.ndarray:
    """Holm-Bonferroni adjusted p-values along the last axis (NaN counts as 1)."""
    p = np.where(np.isfinite(p), p, 1.0)
    m = p.shape[-1]
    order = np.argsort(p, axis=-1, kind="stable")
    ps = np.take_along_axis(p, order, axis=-1)
    adj = np.minimum(1.0, np.maximum.accumulate(ps * (m - np.arange(m)), axis=-1))
    out = np.empty_like(adj)
    np.put_along_axis(out, order, adj, axis=-1)
    return out


def wilcoxon_pairs(x: np.ndarray) -> tuple[list[tuple[int, int]], np.ndarray, np.ndarray]:
    """x: (..., n, k) paired ratings of k systems (n observations, complete). -> (pairs (i, j), two-sided
    p (..., n_pairs), direction (..., n_pairs): +1 when i is rated above j by the signed ranks, -1 below, 0 none)."""
    k = x.shape[-1]
    pairs = list(combinations(range(k), 2))
    d = np.stack([x[..., i] - x[..., j] for i, j in pairs], axis=-2)  # (..., P, n)
    with np.errstate(all="ignore"):
        p = stats.wilcoxon(d, axis=-1, zero_method="wilcox").pvalue
    ranks = stats.rankdata(np.abs(d), axis=-1)
    ranks = np.where(d == 0, 0.0, ranks)
    direction = np.sign(np.sum(np.sign(d) * ranks, axis=-1)).astype(int)
    return pairs, np.where(np.isfinite(p), p, 1.0), direction


def beats_matrix(k: int, pairs, p_adj: np.ndarray, direction: np.ndarray, alpha: float) -> np.ndarray:
    """(..., k, k): +1 where the row system significantly beats the column system, -1 where it loses, 0 else."""
    out = np.zeros(p_adj.shape[:-1] + (k, k), int)
    sig = (p_adj < alpha) * direction
    for n, (i, j) in enumerate(pairs):
        out[..., i, j] = sig[..., n]
        out[..., j, i] = -sig[..., n]
    return out


def bootstrap_median_ci(values: np.ndarray, n_boot: int, alpha: float, rng) -> tuple[float, float, float]:
    v = np.asarray(values, float)
    v = v[np.isfinite(v)]
    if not len(v):
        return (np.nan, np.nan, np.nan)
    meds = np.median(v[rng.integers(0, len(v), size=(n_boot, len(v)))], axis=1)
    lo, hi = np.quantile(meds, [alpha / 2, 1 - alpha / 2])
    return float(np.median(v)), float(lo), float(hi)


def rank_systems(names: list[str], beats: np.ndarray, primary: np.ndarray, secondary: np.ndarray) -> list[str]:
    """Order by significant wins minus losses, then `primary`, then `secondary` (both higher first)."""
    score = beats.sum(axis=1)
    order = sorted(range(len(names)), key=lambda i: (-score[i], -primary[i], -secondary[i], names[i]))
    return [names[i] for i in order]


def paired_matrix(ratings: pd.DataFrame, systems: list[str]) -> np.ndarray:
    """(n, k): one row per (assignment, page) that rated every system."""
    r = ratings[ratings["kind"] == "system"]
    wide = r.pivot_table(index=["assignment", "page"], columns="system", values="rating", aggfunc="mean")
    wide = wide.reindex(columns=systems)
    return wide.dropna().to_numpy(float)


PARALLEL_TESTS = ("wilcoxon_holm", "anova_tukey")


def analyze_parallel(ratings: pd.DataFrame, systems: list[str], alpha: float, n_boot: int, seed: int,
                     test: str = "wilcoxon_holm") -> dict:
    """Both tests are computed and reported; `test` decides which one's significant differences rank the systems
    (wilcoxon_holm: pairwise Wilcoxon, Holm; anova_tukey: repeated-measures ANOVA and Tukey HSD, the paper's)."""
    from .anova import anova_tukey

    if test not in PARALLEL_TESTS:
        raise ValueError(f"test must be one of {PARALLEL_TESTS}, got {test!r}")
    rng = np.random.default_rng(seed)
    use = ratings[(ratings["kind"] == "system") & (ratings["page_kind"] == "rating")]
    x = paired_matrix(use, systems)
    per = {}
    for s in systems:
        v = use.loc[use["system"] == s, "rating"].to_numpy(float)
        med, lo, hi = bootstrap_median_ci(v, n_boot, alpha, rng)
        per[s] = {"n": int(len(v)), "median": med, "ci_low": lo, "ci_high": hi,
                  "mean": float(np.mean(v)) if len(v) else np.nan, "sd": float(np.std(v, ddof=1)) if len(v) > 1 else np.nan}
    if len(x) < 1:
        pairs, p, direction = list(combinations(range(len(systems)), 2)), np.ones(len(systems) * (len(systems) - 1) // 2), \
            np.zeros(len(systems) * (len(systems) - 1) // 2, int)
    else:
        pairs, p, direction = wilcoxon_pairs(x)
    p_adj = holm(p)
    beats = beats_matrix(len(systems), pairs, p_adj, direction, alpha)
    tests = [{"a": systems[i], "b": systems[j], "n_pairs": int(len(x)),
              "median_difference": float(np.median(x[:, i] - x[:, j])) if len(x) else np.nan,
              "mean_difference": float(np.mean(x[:, i] - x[:, j])) if len(x) else np.nan,
              "p": float(p[n]), "p_holm": float(p_adj[n]), "significant": bool(p_adj[n] < alpha),
              "winner": (systems[i] if direction[n] > 0 else systems[j]) if p_adj[n] < alpha and direction[n] else ""}
             for n, (i, j) in enumerate(pairs)]
    med = np.array([per[s]["median"] for s in systems])
    mean = np.array([per[s]["mean"] for s in systems])
    at = anova_tukey(use, systems, alpha)
    decide = beats if test == "wilcoxon_holm" else np.asarray(at["beats"])
    ranking = rank_systems(systems, decide, np.nan_to_num(med, nan=-1), np.nan_to_num(mean, nan=-1))
    return {"systems": per, "tests": tests, "beats": decide.tolist(), "beats_wilcoxon_holm": beats.tolist(),
            "ranking": ranking, "paired_observations": int(len(x)), "test": test, "anova_tukey": at}


def analyze_pairwise(ratings: pd.DataFrame, systems: list[str], alpha: float) -> dict:
    """Preference shares per pair of systems, binomial tests (Holm), win shares per system."""
    use = ratings[(ratings["page_kind"] == "pair") & (ratings["kind"] == "system")]
    per_page = use.groupby(["assignment", "page"], sort=False)
    counts: dict[tuple[str, str], list[int]] = {}
    shown = {s: 0 for s in systems}
    won = {s: 0 for s in systems}
    for _, g in per_page:
        if len(g) != 2:
            continue
        a, b = g["system"].tolist()
        sa, sb = g["stimulus"].tolist()
        choice = g["choice"].iloc[0]
        key = tuple(sorted((a, b), key=systems.index))
        c = counts.setdefault(key, [0, 0, 0])  # first system, second system, no preference
        winner = a if choice == sa else b if choice == sb else None
        c[2 if winner is None else (0 if winner == key[0] else 1)] += 1
        for s in (a, b):
            shown[s] += 1
        if winner:
            won[winner] += 1
    # only the pairs the study compared count towards the correction
    pairs = [(i, j) for i, j in combinations(range(len(systems)), 2) if (systems[i], systems[j]) in counts]
    p = np.ones(len(pairs))
    rows = []
    for n, (i, j) in enumerate(pairs):
        ca, cb, cn = counts[(systems[i], systems[j])]
        if ca + cb:
            p[n] = stats.binomtest(ca, ca + cb, 0.5).pvalue
        rows.append({"a": systems[i], "b": systems[j], "prefer_a": ca, "prefer_b": cb, "no_preference": cn})
    p_adj = holm(p)
    direction = np.array([np.sign(r["prefer_a"] - r["prefer_b"]) for r in rows], int)
    beats = beats_matrix(len(systems), pairs, p_adj, direction, alpha)
    for n, r in enumerate(rows):
        tot = r["prefer_a"] + r["prefer_b"] + r["no_preference"]
        r.update({"share_a": r["prefer_a"] / tot if tot else np.nan, "share_b": r["prefer_b"] / tot if tot else np.nan,
                  "share_none": r["no_preference"] / tot if tot else np.nan, "p": float(p[n]),
                  "p_holm": float(p_adj[n]), "significant": bool(p_adj[n] < alpha),
                  "winner": (r["a"] if direction[n] > 0 else r["b"]) if p_adj[n] < alpha and direction[n] else ""})
    share = np.array([won[s] / shown[s] if shown[s] else 0.0 for s in systems])
    ranking = rank_systems(systems, beats, share, share)
    return {"pairs": rows, "win_share": {s: float(v) for s, v in zip(systems, share)}, "beats": beats.tolist(),
            "ranking": ranking}


def velocity_relation(ratings: pd.DataFrame, stimuli: pd.DataFrame, design: str) -> tuple[pd.DataFrame, dict]:
    """Per stimulus (the systems' own stimuli): mean arm angular velocity and mean rating (parallel) or win share
    (pairwise); Pearson and Spearman correlations."""
    use = ratings[(ratings["kind"] == "system") & (ratings["page_kind"] != "check")]
    if design == "parallel":
        score = use.groupby("stimulus")["rating"].mean().rename("score")
    else:
        won = (use["choice"] == use["stimulus"]).groupby(use["stimulus"]).mean()
        score = won.rename("score")
    df = stimuli[stimuli["kind"] == "system"].set_index("stimulus")[["system", "item", "arm_angular_velocity"]]
    df = df.join(score, how="inner").reset_index()
    df = df[np.isfinite(df["arm_angular_velocity"]) & np.isfinite(df["score"])]
    out = {"n": int(len(df))}
    if len(df) >= 3 and df["arm_angular_velocity"].nunique() > 1 and df["score"].nunique() > 1:
        pr = stats.pearsonr(df["arm_angular_velocity"], df["score"])
        sr = stats.spearmanr(df["arm_angular_velocity"], df["score"])
        out.update(pearson_r=float(pr.statistic), pearson_p=float(pr.pvalue), spearman_rho=float(sr.statistic),
                   spearman_p=float(sr.pvalue))
    return df, out


# -- the many-study check ------------------------------------------------------------------------------------
def simulated_parallel_studies(n_studies: int, truth: np.ndarray, raters: int, items: int, params, seed: int,
                               alpha: float = 0.05) -> dict:
    """Simulate n_studies parallel studies at once (attentive raters of simulate.RaterParams, each rating every
    item page) and test them as analyze_parallel does. -> {"beats": (S, k, k), "p_holm": (S, P), "pairs"}."""
    from .simulate import perceived

    rng = np.random.default_rng(seed)
    k = len(truth)
    bias = rng.normal(0.0, params.bias_sd, size=(n_studies, raters, 1, 1))
    dev = rng.normal(0.0, params.stimulus_sd, size=(n_studies, 1, items, k)) if params.stimulus_sd else 0.0
    true = np.broadcast_to(np.asarray(truth, float) + dev, (n_studies, raters, items, k))
    x = perceived(true, bias, True, params, rng).reshape(n_studies, raters * items, k)
    pairs, p, direction = wilcoxon_pairs(x)
    p_adj = holm(p)
    return {"beats": beats_matrix(k, pairs, p_adj, direction, alpha), "p_holm": p_adj, "pairs": pairs,
            "medians": np.median(x, axis=1)}
