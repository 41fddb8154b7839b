"""The paper's analysis of a parallel rating study: one-way repeated-measures ANOVA over the systems, then Tukey's
HSD on the pairs (docs/study.md, "Analysis").

The subjects are the raters: each rater's mean rating of each system over the pages they rated (raters who did
not rate every system are left out). The ANOVA's error term is the system x rater interaction; its p is given
as is and with the Greenhouse-Geisser correction for non-sphericity. Tukey's HSD for a within-rater design uses
that error term: q = |mean_i - mean_j| / sqrt(MS_error / n) on the studentized range with k systems and
(n - 1)(k - 1) degrees of freedom; for two systems it is the paired t-test.
"""

from __future__ import annotations

from itertools import combinations

import numpy as np
import pandas as pd
from scipy import stats


def rater_means(ratings: pd.DataFrame, systems: list[str]) -> tuple[np.ndarray, list[str]]:
    """(n raters, k systems) mean ratings of the raters who rated every system, and their ids (the worker; the
    assignment where a table has no worker column)."""
    r = ratings[(ratings["kind"] == "system") & (ratings["page_kind"] == "rating")]
    who = "worker" if "worker" in r.columns else "assignment"
    wide = r.pivot_table(index=who, columns="system", values="rating", aggfunc="mean").reindex(columns=systems)
    wide = wide.dropna()
    return wide.to_numpy(float), [str(w) for w in wide.index]


def rm_anova(x: np.ndarray) -> dict:
    """x (n subjects, k conditions) -> F, degrees of freedom, p, Greenhouse-Geisser epsilon and p, partial eta²."""
    n, k = x.shape
    if n < 2 or k < 2:
        return {"n": int(n), "k": int(k), "F": np.nan, "df_systems": k - 1, "df_error": max(0, (n - 1) * (k - 1)),
                "p": np.nan, "epsilon_gg": np.nan, "p_gg": np.nan, "partial_eta_sq": np.nan, "ms_error": np.nan}
    grand = x.mean()
    ss_sys = n * ((x.mean(0) - grand) ** 2).sum()
    ss_sub = k * ((x.mean(1) - grand) ** 2).sum()
    ss_err = max(((x - grand) ** 2).sum() - ss_sys - ss_sub, 0.0)
    df1, df2 = k - 1, (n - 1) * (k - 1)
    ms_err = ss_err / df2
    f = (ss_sys / df1) / ms_err if ms_err > 0 else np.inf
    centre = np.eye(k) - 1.0 / k
    c = centre @ np.cov(x, rowvar=False) @ centre
    denom = (k - 1) * (c ** 2).sum()
    eps = float(np.clip(np.trace(c) ** 2 / denom, 1.0 / (k - 1), 1.0)) if denom > 0 else 1.0
    return {"n": int(n), "k": int(k), "F": float(f), "df_systems": df1, "df_error": df2,
            "p": float(stats.f.sf(f, df1, df2)), "epsilon_gg": eps, "p_gg": float(stats.f.sf(f, eps * df1, eps * df2)),
            "partial_eta_sq": float(ss_sys / (ss_sys + ss_err)) if ss_sys + ss_err > 0 else np.nan,
            "ms_error": float(ms_err)}


def tukey_hsd(x: np.ndarray, anova: dict, alpha: float) -> list[dict]:
    """Every pair (i < j): mean difference, its Tukey interval, q and p on the ANOVA's error term."""
    n, k = x.shape
    means = x.mean(0) if n else np.full(k, np.nan)
    out = []
    df2, ms = anova["df_error"], anova["ms_error"]
    se = np.sqrt(ms / n) if n and np.isfinite(ms) else np.nan
    q_crit = stats.studentized_range.ppf(1 - alpha, k, df2) if df2 > 0 else np.nan
    for i, j in combinations(range(k), 2):
        d = float(means[i] - means[j])
        if not np.isfinite(se):
            q, p = np.nan, np.nan
        elif se == 0:
            q, p = (np.inf, 0.0) if d else (0.0, 1.0)
        else:
            q = abs(d) / se
            p = float(stats.studentized_range.sf(q, k, df2))
        out.append({"i": i, "j": j, "mean_difference": d, "ci_low": d - q_crit * se, "ci_high": d + q_crit * se,
                    "q": float(q), "p": float(p) if np.isfinite(p) else 1.0})
    return out


def anova_tukey(ratings: pd.DataFrame, systems: list[str], alpha: float) -> dict:
    """The paper's test on a parallel study: {"anova", "tukey" (pairs by name), "beats" (k, k), "raters"}."""
    x, raters = rater_means(ratings, systems)
    a = rm_anova(x)
    pairs = tukey_hsd(x, a, alpha)
    k = len(systems)
    beats = np.zeros((k, k), int)
    rows = []
    for t in pairs:
        i, j = t.pop("i"), t.pop("j")
        sig = t["p"] < alpha and t["mean_difference"] != 0
        w = (systems[i] if t["mean_difference"] > 0 else systems[j]) if sig else ""
        if sig:
            s = 1 if t["mean_difference"] > 0 else -1
            beats[i, j], beats[j, i] = s, -s
        rows.append({"a": systems[i], "b": systems[j], **t, "significant": bool(sig), "winner": w})
    return {"anova": a, "tukey": rows, "beats": beats.tolist(), "raters": len(raters),
            "means": {s: float(v) for s, v in zip(systems, x.mean(0))} if len(x) else {}}
