"""Pairwise battles, analysed as the GENEA leaderboard (2025) analyses them (docs/study.md, "Battles").

A battle is one rater's vote on two clips of one input: `model_a` or `model_b` wins, clearly (`is_strong`) or
slightly, or it is a tie. The leaderboard's published analysis (genea-workshop/leaderboard-statistical-analysis,
helpers.py `compute_mle_elo`, `bootstrap_elo`, `win_rate_split_ties`), which this module follows:

- **Bradley-Terry by maximum likelihood.** Every ordered pair (a, b) gets the weight 4 x a's strong wins over b
  + 2 x its weak wins + 1 x their ties (a tie counts once each way); the ratings maximise
  sum W[a, b] log P(a beats b), P = 1 / (1 + 10^((R_b - R_a) / 400)), with no prior. The ratings are centred on
  1000 (their mean, per connected group of systems). The published fit runs scikit-learn's logistic regression;
  here a damped Newton solve does it for many weight matrices at once (`fit_bradley_terry`), to the same optimum.
- **Which pairs the published fit keeps.** It adds five count tables (strong / weak wins as A, ties, weak /
  strong wins as B) with pandas, whose alignment leaves a pair out when a system is absent from one table as
  a row or a column: only systems that won strongly and weakly in both seats and tied in both seats (when the
  votes have ties at all) are fitted; the others keep 1000, and a system that never won nor tied has no rating.
  `rule="published"` reproduces that (on a large vote file every system qualifies); `rule="all_votes"` fits
  every vote.
- **Intervals** from a bootstrap over raters: each round draws the raters with replacement (NumPy's legacy
  generator seeded 42, as published, so the rounds are the published ones) and refits; the 95 % interval is the
  2.5 / 97.5 % quantiles of the rounds. A round's fit is linear in per-rater count tables, so 10 000 rounds
  are one matrix product and one batched solve.
- **Mismatched speech** (`X` against `X_Mismatched`): the share of decisive votes won by the matched version with a
  two-sided binomial test, and the published split-ties win rate (weak win 1, strong win 2 of 2, tie 1/2 of 1)
  with its rater bootstrap.
"""

from __future__ import annotations

import json
import logging
import math
import warnings
from dataclasses import dataclass

import numpy as np
import pandas as pd
from scipy import stats
from scipy.special import expit

from tgt_dataset.errors import InputError
from tgt_dataset.input_guard import check_size, excerpt, sniff_text

BATTLE_COLUMNS = ("user", "input_code", "model_a", "model_b", "winner", "is_strong", "juiceOptions",
                  "juiceOtherReason")
TIES = ("tie", "tie (bothbad)")
WINNERS = ("model_a", "model_b") + TIES
MISMATCHED = "_Mismatched"
log = logging.getLogger(__name__)
SCALE, BASE, INIT_RATING = 400.0, 10.0, 1000.0
RULES = ("published", "all_votes")
# vote categories, in the order of the published count tables
A_WEAK, A_STRONG, TIE, B_WEAK, B_STRONG = range(5)
WEIGHT = {A_WEAK: 2.0, A_STRONG: 4.0, TIE: 1.0, B_WEAK: 2.0, B_STRONG: 4.0}


# -- reading ------------------------------------------------------------------------------------------------
def is_battle_file(path) -> bool:
    """True when the CSV's header holds the leaderboard's battle columns."""
    with open(path, encoding="utf-8-sig", errors="replace") as fh:
        head = fh.readline().strip().split(",")
    return all(c in head for c in ("user", "model_a", "model_b", "winner", "is_strong"))


def _bool(v, path, line: int, what: str):
    if isinstance(v, (bool, np.bool_)):
        return bool(v)
    if v is None or (isinstance(v, float) and math.isnan(v)):
        return None
    s = str(v).strip().lower()
    if s in ("true", "1"):
        return True
    if s in ("false", "0"):
        return False
    if s in ("", "none", "nan"):
        return None
    raise InputError(path, f"line {line}: {what} is {excerpt(str(v), 20)}, expected True or False")


def read_battles(path) -> pd.DataFrame:
    """The leaderboard's battle CSV -> one row per vote, checked; `user_order` is the raters' order as the
    published bootstrap sorts them (pandas' order of the column as read)."""
    check_size(path, "mturk_csv")
    sniff_text(path, "mturk_csv", what="a battle CSV")
    try:
        raw = pd.read_csv(path, keep_default_na=True)
    except (ValueError, UnicodeDecodeError) as e:
        raise InputError(path, f"not a readable CSV ({excerpt(str(e), 120)})") from None
    missing = [c for c in BATTLE_COLUMNS[:6] if c not in raw.columns]
    if missing:
        raise InputError(path, f"not a battle CSV: no {', '.join(missing)} column (expected "
                         f"{','.join(BATTLE_COLUMNS)})")
    if not len(raw):
        raise InputError(path, "the battle CSV has a header but no votes")
    for c in ("user", "model_a", "model_b", "winner"):
        bad = raw[c].isna() | (raw[c].astype(str).str.strip() == "")
        if bad.any():
            raise InputError(path, f"line {int(np.flatnonzero(bad.to_numpy())[0]) + 2}: empty {c}")
    winner = raw["winner"].astype(str).str.strip()
    bad = ~winner.isin(WINNERS)
    if bad.any():
        i = int(np.flatnonzero(bad.to_numpy())[0])
        raise InputError(path, f"line {i + 2}: winner is {excerpt(winner.iloc[i], 30)}, expected one of "
                         f"{', '.join(WINNERS)}")
    strong = [_bool(v, path, i + 2, "is_strong") for i, v in enumerate(raw["is_strong"].tolist())]
    for i, (w, s) in enumerate(zip(winner, strong)):
        if w in ("model_a", "model_b") and s is None:
            raise InputError(path, f"line {i + 2}: a decided vote ({w}) needs is_strong True or False")
    # a system against itself says nothing of either: its weight cancels in the fit (as in the published one,
    # which skips the diagonal), but the vote stays, as there, in its rater's bootstrap draws and count tables
    same = (raw["model_a"].astype(str).str.strip() == raw["model_b"].astype(str).str.strip()).to_numpy()
    if same.all():
        raise InputError(path, "every vote compares a system with itself")
    if same.any():
        i = int(np.flatnonzero(same)[0])
        log.warning("%s: %d votes compare a system with itself (first: line %d, %s): they weigh nothing", path,
                    int(same.sum()), i + 2, excerpt(raw["model_a"].iloc[i], 40))
    order = {u: n for n, u in enumerate(pd.Series(raw["user"].unique()).sort_values(kind="stable").tolist())}
    out = pd.DataFrame({
        "user": raw["user"].astype(str), "user_order": raw["user"].map(order).astype(int),
        "input_code": _text(raw, "input_code"), "model_a": raw["model_a"].astype(str).str.strip(),
        "model_b": raw["model_b"].astype(str).str.strip(), "winner": winner,
        "is_strong": [bool(s) for s in strong],
        "juiceOptions": _text(raw, "juiceOptions"), "juiceOtherReason": _text(raw, "juiceOtherReason")})
    return out


def _text(raw: pd.DataFrame, col: str) -> pd.Series:
    """A free-text column as text ("" where empty or absent)."""
    if col not in raw:
        return pd.Series("", index=raw.index)
    c = raw[col].astype(object)
    return c.where(c.notna(), "").astype(str)


def votes_table(votes: pd.DataFrame) -> pd.DataFrame:
    """Votes made here (a pairwise study's answers: evaluation/study/pairwise_votes.py) in read_battles' form."""
    out = votes.loc[:, list(BATTLE_COLUMNS)].copy()
    for c in BATTLE_COLUMNS:
        if c != "is_strong":
            out[c] = out[c].astype(str)
    out["is_strong"] = out["is_strong"].astype(bool)
    order = {u: n for n, u in enumerate(sorted(out["user"].unique()))}
    out["user_order"] = out["user"].map(order).astype(int)
    return out


def other_reason(value) -> str:
    """A vote's own reason: the leaderboard writes it as a JSON string (`"..."`, `""` for none)."""
    s = str(value or "").strip()
    if len(s) >= 2 and s[0] == s[-1] == '"':
        try:
            s = str(json.loads(s))
        except ValueError:
            pass
    return s.strip()


def parse_reasons(value) -> list[str]:
    """A vote's JUICE reasons: a JSON list (or `{}` / empty for none)."""
    s = str(value or "").strip()
    if s in ("", "{}", "[]", "nan"):
        return []
    try:
        v = json.loads(s)
    except ValueError:
        return [s]
    return [str(x) for x in v] if isinstance(v, list) else []


# -- per-rater count tables ---------------------------------------------------------------------------------
@dataclass(frozen=True)
class VoteTables:
    systems: list[str]
    users: list[str]  # in the published bootstrap's order
    weights: np.ndarray  # (U, k, k): rater u's W[a, b]
    seen: np.ndarray  # (U, 5, 2, k): rater u's votes of each category with the system as A (0) or B (1)


def categories(battles: pd.DataFrame) -> np.ndarray:
    w = battles["winner"].to_numpy()
    s = battles["is_strong"].to_numpy(bool)
    tie = np.isin(w, TIES)
    return np.where(tie, TIE, np.where(w == "model_a", np.where(s, A_STRONG, A_WEAK),
                                       np.where(s, B_STRONG, B_WEAK)))


def vote_tables(battles: pd.DataFrame, systems: list[str] | None = None) -> VoteTables:
    systems = systems or sorted(set(battles["model_a"]) | set(battles["model_b"]))
    idx = {s: n for n, s in enumerate(systems)}
    k = len(systems)
    users = battles.sort_values("user_order", kind="stable")["user"].drop_duplicates().tolist()
    uidx = {u: n for n, u in enumerate(users)}
    u = battles["user"].map(uidx).to_numpy(int)
    a = battles["model_a"].map(idx).to_numpy(int)
    b = battles["model_b"].map(idx).to_numpy(int)
    c = categories(battles)
    weights = np.zeros((len(users), k, k))
    for cat, wt in WEIGHT.items():
        m = c == cat
        win, lose = (a[m], b[m]) if cat in (A_WEAK, A_STRONG, TIE) else (b[m], a[m])
        np.add.at(weights, (u[m], win, lose), wt)
        if cat == TIE:
            np.add.at(weights, (u[m], lose, win), wt)
    seen = np.zeros((len(users), 5, 2, k))
    np.add.at(seen, (u, c, 0, a), 1.0)
    np.add.at(seen, (u, c, 1, b), 1.0)
    return VoteTables(systems, users, weights, seen)


def published_fit_sets(seen: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """seen (..., 5, 2, k) vote counts -> (fitted (..., k), rated (..., k)): the systems whose pairs the published
    fit keeps, and those it gives a rating at all (the others are absent from its result)."""
    p = seen > 0
    A, B = p[..., 0, :], p[..., 1, :]  # (..., 5, k)
    any_tie = A[..., TIE, :].any(-1, keepdims=True)
    tie_set = np.where(any_tie, A[..., TIE, :] & B[..., TIE, :], True)
    rows = A[..., A_WEAK, :] & A[..., A_STRONG, :] & tie_set & B[..., B_WEAK, :] & B[..., B_STRONG, :]
    cols = B[..., A_WEAK, :] & B[..., A_STRONG, :] & tie_set & A[..., B_WEAK, :] & A[..., B_STRONG, :]
    rated = A[..., A_WEAK, :] | A[..., A_STRONG, :] | A[..., TIE, :] | B[..., TIE, :] | B[..., B_WEAK, :] | \
        B[..., B_STRONG, :]
    return rows & cols, rated


# -- the fit ------------------------------------------------------------------------------------------------
def _loglik(W: np.ndarray, s: np.ndarray) -> np.ndarray:
    d = s[..., :, None] - s[..., None, :]
    return -(W * np.logaddexp(0.0, -d)).sum((-1, -2))


def fit_bradley_terry(W: np.ndarray, iters: int = 100, tol: float = 1e-9) -> tuple[np.ndarray, np.ndarray]:
    """W (..., k, k): W[a, b] the weight of a beating b -> (Elo ratings (..., k), converged (...,)).

    Damped Newton from 0 on the natural parameters; the step uses the pseudo-inverse of the (Laplacian)
    Hessian, so every connected group of systems keeps a zero sum (its mean Elo 1000), a system with no vote
    stays at 1000, and the optimum is the one the published logistic regression (started at 0) reaches."""
    W = np.asarray(W, float)
    lead, k = W.shape[:-2], W.shape[-1]
    W = W.reshape(-1, k, k) * (1.0 - np.eye(k))  # a system against itself carries no information
    N = W + W.transpose(0, 2, 1)
    s = np.zeros(W.shape[:2])
    ll = _loglik(W, s)
    scale = 1.0 + N.sum((1, 2))
    done = np.zeros(len(W), bool)
    for _ in range(iters):
        d = s[:, :, None] - s[:, None, :]
        p = expit(d)
        g = (W * (1.0 - p)).sum(2) - (W.transpose(0, 2, 1) * p).sum(2)
        done = np.abs(g).max(1) <= tol * scale
        if done.all():
            break
        h = N * p * (1.0 - p)
        lap = -h
        lap[:, np.arange(k), np.arange(k)] = h.sum(2)
        # rcond well above rounding: a group's all-equal direction (eigenvalue 0, computed as ~1e-16 of the
        # largest) must be cut, or the step drifts the group's mean
        step = np.einsum("rij,rj->ri", np.linalg.pinv(lap, rcond=1e-10, hermitian=True), g)
        step[done] = 0.0
        t = np.ones(len(W))
        for _ in range(40):  # halve the step where it does not raise the likelihood
            new = s + t[:, None] * step
            ll_new = _loglik(W, new)
            bad = ll_new < ll - 1e-12 * scale
            if not bad.any():
                break
            t = np.where(bad, t / 2, t)
        s, ll = new, ll_new
    elo = SCALE * s / math.log(BASE) + INIT_RATING
    return elo.reshape(*lead, k), done.reshape(lead)


def elo_from_tables(weights: np.ndarray, seen: np.ndarray, rule: str) -> tuple[np.ndarray, np.ndarray]:
    """Summed count tables (..., k, k) and (..., 5, 2, k) -> (Elo (..., k), NaN where the rule rates no value;
    converged (...))."""
    if rule == "published":
        fitted, rated = published_fit_sets(seen)
        W = weights * (fitted[..., :, None] & fitted[..., None, :])
    else:
        W = weights
        rated = (seen.sum((-3, -2)) > 0)
    elo, ok = fit_bradley_terry(W)
    return np.where(rated, elo, np.nan), ok


def bootstrap_counts(n_users: int, rounds: int, seed: int) -> np.ndarray:
    """(rounds, n_users): how often each rater is drawn in each round (NumPy's legacy generator, drawn as the
    published bootstrap draws, so its rounds are reproduced)."""
    rs = np.random.RandomState(seed)
    out = np.zeros((rounds, n_users), np.int32)
    for r in range(rounds):
        out[r] = np.bincount(rs.choice(n_users, size=n_users, replace=True), minlength=n_users)
    return out


def bootstrap_elo(t: VoteTables, rounds: int, seed: int, rule: str,
                  chunk: int = 2500) -> tuple[np.ndarray, int, np.ndarray]:
    """(rounds, k) Elo of each bootstrap round over raters (NaN where a round rates a system not at all), the
    number of rounds whose fit did not converge, and per system the rounds whose fit left it out (published)."""
    counts = bootstrap_counts(len(t.users), rounds, seed).astype(float)
    k = len(t.systems)
    wflat, sflat = t.weights.reshape(len(t.users), -1), t.seen.reshape(len(t.users), -1)
    out, bad, left_out = np.empty((rounds, k)), 0, np.zeros(k, int)
    for lo in range(0, rounds, chunk):
        c = counts[lo:lo + chunk]
        seen = (c @ sflat).reshape(-1, 5, 2, k)
        elo, ok = elo_from_tables((c @ wflat).reshape(-1, k, k), seen, rule)
        out[lo:lo + chunk] = elo
        bad += int((~ok).sum())
        if rule == "published":
            left_out += (~published_fit_sets(seen)[0]).sum(0)
    return out, bad, left_out


def win_fraction(battles: pd.DataFrame, systems: list[str]) -> np.ndarray:
    """(k, k): of the decided votes between row and column, the share the row won (NaN: never decided)."""
    idx = {s: n for n, s in enumerate(systems)}
    k = len(systems)
    won, total = np.zeros((k, k)), np.zeros((k, k))
    d = battles[battles["winner"].isin(["model_a", "model_b"])]
    a = d["model_a"].map(idx).to_numpy(int)
    b = d["model_b"].map(idx).to_numpy(int)
    a_won = (d["winner"] == "model_a").to_numpy()
    w, lo = np.where(a_won, a, b), np.where(a_won, b, a)
    np.add.at(won, (w, lo), 1)
    np.add.at(total, (a, b), 1)
    total = total + total.T
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(total > 0, won / total, np.nan)


def reason_counts(battles: pd.DataFrame) -> dict:
    """The JUICE reasons: how often each was given, overall and per system the voter preferred."""
    overall: dict[str, int] = {}
    by_winner: dict[str, dict[str, int]] = {}
    for r in battles.itertuples(index=False):
        rs = parse_reasons(r.juiceOptions)
        winner = r.model_a if r.winner == "model_a" else r.model_b if r.winner == "model_b" else None
        for x in rs:
            overall[x] = overall.get(x, 0) + 1
            if winner is not None:
                by_winner.setdefault(winner, {}).setdefault(x, 0)
                by_winner[winner][x] += 1
    other = int(sum(bool(other_reason(v)) for v in battles["juiceOtherReason"]))
    return {"overall": dict(sorted(overall.items(), key=lambda kv: (-kv[1], kv[0]))), "by_winner": by_winner,
            "other_reason_given": other, "votes_without_reason": int(sum(not parse_reasons(v)
                                                                         for v in battles["juiceOptions"]))}


# -- mismatched speech --------------------------------------------------------------------------------------
def mismatch_pairs(battles: pd.DataFrame) -> pd.Series:
    """Per vote, the matched system's name when the vote pairs a system with its own mismatched version, else ""."""
    a, b = battles["model_a"], battles["model_b"]
    return pd.Series(np.where(b == a + MISMATCHED, a, np.where(a == b + MISMATCHED, b, "")), index=battles.index)


def split_ties_win_rate(t: VoteTables, counts: np.ndarray | None = None) -> np.ndarray:
    """The published split-ties win rate per system (weak win 1 of 1, strong win 2 of 2, tie 1/2 of 1), from the
    raters' count tables; counts (R, U) weights raters per round (None: every rater once). -> (R, k) or (k,)."""
    seen = t.seen.sum(0) if counts is None else np.einsum("ru,u...->r...", counts, t.seen)
    A, B = seen[..., 0, :], seen[..., 1, :]
    wins = A[..., A_WEAK, :] + B[..., B_WEAK, :] + 2 * (A[..., A_STRONG, :] + B[..., B_STRONG, :]) + \
        0.5 * (A[..., TIE, :] + B[..., TIE, :])
    shown = (A[..., A_WEAK, :] + B[..., A_WEAK, :] + A[..., B_WEAK, :] + B[..., B_WEAK, :]) + \
        2 * (A[..., A_STRONG, :] + B[..., A_STRONG, :] + A[..., B_STRONG, :] + B[..., B_STRONG, :]) + \
        A[..., TIE, :] + B[..., TIE, :]
    # a strong win is 2 of 2 appearances for both systems of the vote; a weak one 1 of 1
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(shown > 0, wins / shown, np.nan)


def analyze_mismatch(battles: pd.DataFrame, alpha: float) -> list[dict]:
    """Per system compared with its mismatched version: matched wins, mismatched wins, ties, the matched share
    of the decisive votes, a two-sided binomial test against 1/2 (Holm over the systems)."""
    from .analysis import holm

    matched = mismatch_pairs(battles)
    rows = []
    for s in sorted(set(matched) - {""}):
        g = battles[matched == s]
        won_name = np.where(g["winner"] == "model_a", g["model_a"], np.where(g["winner"] == "model_b",
                                                                             g["model_b"], ""))
        m_w, mm_w = int((won_name == s).sum()), int((won_name == s + MISMATCHED).sum())
        p = stats.binomtest(m_w, m_w + mm_w, 0.5).pvalue if m_w + mm_w else 1.0
        rows.append({"system": s, "votes": int(len(g)), "matched_wins": m_w, "mismatched_wins": mm_w,
                     "ties": int(len(g) - m_w - mm_w), "matched_share": m_w / (m_w + mm_w) if m_w + mm_w else np.nan,
                     "p": float(p)})
    if rows:
        adj = holm(np.array([r["p"] for r in rows]))
        for r, pa in zip(rows, adj):
            r.update(p_holm=float(pa), significant=bool(pa < alpha))
    return rows


# -- the whole analysis -------------------------------------------------------------------------------------
def analyze_battles(battles: pd.DataFrame, rounds: int, seed: int, rule: str, alpha: float) -> dict:
    """Elo (Bradley-Terry), rater-bootstrap intervals, win fractions, reasons and, where votes pair a system
    with its mismatched version, the mismatched-speech analysis. -> a JSON-ready dict with `ranking`."""
    if rule not in RULES:
        raise ValueError(f"rule must be one of {RULES}, got {rule!r}")
    t = vote_tables(battles)
    k = len(t.systems)
    elo, ok = elo_from_tables(t.weights.sum(0), t.seen.sum(0), rule)
    fitted, _ = published_fit_sets(t.seen.sum(0))
    boot, boot_bad, left_out = bootstrap_elo(t, rounds, seed, rule) if rounds else \
        (np.full((0, k), np.nan), 0, np.zeros(k, int))
    with warnings.catch_warnings():  # a system no round rates: an all-NaN column, its interval None
        warnings.simplefilter("ignore", RuntimeWarning)
        lo, med, hi = (np.nanquantile(boot, q, axis=0) if rounds else np.full(k, np.nan) for q in (0.025, 0.5, 0.975))
    systems = {s: {"elo": _num(elo[i]), "ci95": [_num(lo[i]), _num(hi[i])], "bootstrap_median": _num(med[i]),
                   "fitted": bool(fitted[i]) if rule == "published" else True,
                   "rounds_left_out": int(left_out[i]),
                   "votes": int(((battles["model_a"] == s) | (battles["model_b"] == s)).sum())}
               for i, s in enumerate(t.systems)}
    mm = analyze_mismatch(battles, alpha)
    only_mismatch = bool(mm) and bool((mismatch_pairs(battles) != "").all())
    if only_mismatch:
        rate = split_ties_win_rate(t)
        counts = bootstrap_counts(len(t.users), rounds, seed).astype(float) if rounds else None
        rates = split_ties_win_rate(t, counts) if rounds else np.full((0, k), np.nan)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", RuntimeWarning)
            q = [np.nanquantile(rates, x, axis=0) if rounds else np.full(k, np.nan) for x in (0.025, 0.975)]
        for r in mm:
            for name in (r["system"], r["system"] + MISMATCHED):
                i = t.systems.index(name)
                key = "matched" if name == r["system"] else "mismatched"
                r[f"{key}_win_rate"] = _num(rate[i])
                r[f"{key}_win_rate_ci95"] = [_num(q[0][i]), _num(q[1][i])]
        ranking = [r["system"] for r in sorted(mm, key=lambda r: (-np.nan_to_num(r["matched_share"], nan=-1),
                                                                  r["system"]))]
    else:
        ranking = sorted(t.systems, key=lambda s: (-np.nan_to_num(systems[s]["elo"], nan=-1e9), s))
    wf = win_fraction(battles, t.systems)
    outcome = battles["winner"].where(~battles["winner"].isin(TIES), "tie")
    outcome = np.where(outcome == "tie", "tie", outcome + np.where(battles["is_strong"], " clearly", " slightly"))
    return {"systems_order": t.systems, "elo": systems, "ranking": ranking, "rule": rule,
            "bootstrap": {"rounds": int(rounds), "seed": int(seed), "over": "raters", "not_converged": boot_bad},
            "converged": bool(np.all(ok)), "votes": int(len(battles)), "raters": len(t.users),
            "inputs": int(battles["input_code"].nunique()),
            "outcomes": {str(k_): int(v) for k_, v in pd.Series(outcome).value_counts().sort_index().items()},
            "win_fraction": [[_num(x) for x in row] for row in wf], "reasons": reason_counts(battles),
            "mismatch": mm, "design": "mismatch" if only_mismatch else "elo"}


def _num(x) -> float | None:
    x = float(x)
    return x if math.isfinite(x) else None


def elo_json(res: dict) -> dict:
    """analysis/elo.json: {system: {"elo": x, "ci95": [lo, hi]}}."""
    return {s: {"elo": v["elo"], "ci95": v["ci95"]} for s, v in res["elo"].items()}
