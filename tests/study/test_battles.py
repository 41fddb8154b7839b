"""Pairwise battles (the GENEA leaderboard's votes): Elo, rater bootstrap, mismatched speech, the CSV reader, and
`tgt study import` / `analyze` on a battle file. The oracle is an independent plain implementation of the
published method: five pandas count tables added (their alignment decides which pairs enter), a scikit-learn
logistic regression per fit, the raters drawn per round with NumPy's legacy generator."""

from __future__ import annotations

import json
import math
import subprocess
import sys
import warnings
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from evaluation.study import battles as B
from tgt_dataset.errors import InputError

REAL = Path(__file__).resolve().parents[2].parent / "shared" / "realdata" / "genea" / "battles_mismatch.csv"


def oracle_elo(df: pd.DataFrame) -> pd.Series:
    from sklearn.linear_model import LogisticRegression

    st = df["is_strong"].astype(object)

    def table(mask):
        return pd.pivot_table(df[mask], index="model_a", columns="model_b", aggfunc="size", fill_value=0)

    a_weak, a_strong = table((df.winner == "model_a") & (st == False)), table((df.winner == "model_a") & (st == True))  # noqa: E712
    b_weak, b_strong = table((df.winner == "model_b") & (st == False)), table((df.winner == "model_b") & (st == True))  # noqa: E712
    ties = df.winner.isin(["tie", "tie (bothbad)"])
    if ties.any():
        t = table(ties)
        tie = t + t.T
    else:
        tie = pd.DataFrame(0, index=a_weak.index, columns=a_weak.columns)
    total = a_strong * 4 + a_weak * 2 + tie + b_weak.T * 2 + b_strong.T * 4
    names = list(total.index)
    col = {m: i for i, m in enumerate(names)}
    X, y, w = [], [], []
    for a in total.index:
        for b in total.columns:
            if a == b or b not in total.index or a not in total.columns:
                continue
            if math.isnan(total.loc[a, b]) or math.isnan(total.loc[b, a]):
                continue
            x = np.zeros(len(names))
            x[col[a]], x[col[b]] = math.log(10), -math.log(10)
            X += [x, x]
            y += [1, 0]
            w += [total.loc[a, b], total.loc[b, a]]
    if not X:
        return pd.Series(1000.0, index=names)
    lr = LogisticRegression(fit_intercept=False, C=np.inf, tol=1e-8, max_iter=1000)
    lr.fit(np.array(X), np.array(y), sample_weight=np.array(w))
    return pd.Series(400 * lr.coef_[0] + 1000, index=names)


def oracle_bootstrap(df: pd.DataFrame, rounds: int, seed: int = 42) -> pd.DataFrame:
    np.random.seed(seed)
    groups = dict(tuple(df.groupby("user")))
    users = list(groups)
    out = []
    for _ in range(rounds):
        drawn = np.random.choice(users, size=len(users), replace=True)
        out.append(oracle_elo(pd.concat([groups[u] for u in drawn], ignore_index=True)))
    return pd.DataFrame(out)


def synthetic_votes(path: Path, n_votes: int, k: int, n_users: int, seed: int, tie_share: float = 0.2) -> Path:
    rng = np.random.default_rng(seed)
    true = rng.normal(0, 150, k)
    names = [f"sys{i}" for i in range(k)]
    rows = []
    for v in range(n_votes):
        a, b = rng.choice(k, 2, replace=False)
        p = 1 / (1 + 10 ** ((true[b] - true[a]) / 400))
        if rng.random() < tie_share:
            winner, strong = "tie", ""
        else:
            winner, strong = ("model_a" if rng.random() < p else "model_b"), bool(rng.random() < 0.4)
        reasons = json.dumps(list(rng.choice(["FitRhythmTiming", "EmphasizeCorrectParts"], rng.integers(0, 3),
                                             replace=False)))
        rows.append({"user": f"u{rng.integers(n_users):03d}", "input_code": f"take_{v % 25}", "model_a": names[a],
                     "model_b": names[b], "winner": winner, "is_strong": strong, "juiceOptions": reasons,
                     "juiceOtherReason": "looks stiff" if v % 50 == 0 else ""})
    pd.DataFrame(rows).to_csv(path, index=False)
    return path


def test_elo_equals_the_published_fit(tmp_path):
    f = synthetic_votes(tmp_path / "v.csv", 500, 8, 40, 1)
    res = B.analyze_battles(B.read_battles(f), 0, 42, "published", 0.05)
    want = oracle_elo(pd.read_csv(f))
    for s in want.index:
        assert res["elo"][s]["elo"] == pytest.approx(want[s], abs=0.05)
    assert res["ranking"] == list(want.sort_values(ascending=False).index)


def test_bootstrap_rounds_equal_plain_refits_per_round(tmp_path):
    """Few raters: many rounds leave systems out of the published fit (kept at 1000) or unrated (NaN)."""
    f = synthetic_votes(tmp_path / "v.csv", 300, 6, 6, 3)
    t = B.vote_tables(B.read_battles(f))
    ours, bad, left_out = B.bootstrap_elo(t, 25, 42, "published")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        want = oracle_bootstrap(pd.read_csv(f), 25).reindex(columns=t.systems).to_numpy()
    assert bad == 0
    assert np.array_equal(np.isnan(ours), np.isnan(want))
    assert np.nanmax(np.abs(ours - want)) < 0.01
    assert left_out.sum() > 0  # the rule was exercised


def test_every_bootstrap_round_keeps_the_mean_at_1000(tmp_path):
    """The ratings are fixed only up to a shift; the fit must not drift it (a step along the all-equal direction
    leaves the likelihood unchanged, so no line search sees it)."""
    f = synthetic_votes(tmp_path / "v.csv", 500, 8, 50, 0)
    boot, bad, _ = B.bootstrap_elo(B.vote_tables(B.read_battles(f)), 3000, 42, "all_votes")
    assert bad == 0 and np.abs(boot.mean(1) - 1000).max() < 1e-6


def test_bradley_terry_recovers_the_ratings_of_expected_counts():
    true = np.array([1120.0, 1040.0, 980.0, 860.0])
    true -= true.mean() - 1000
    p = 1 / (1 + 10 ** ((true[None, :] - true[:, None]) / 400))
    elo, ok = B.fit_bradley_terry(100 * p * (1 - np.eye(4)))
    assert ok and np.allclose(elo, true, atol=1e-6)
    # two unconnected groups: each keeps its mean at 1000, and a system with no vote stays at 1000
    W = np.zeros((5, 5))
    W[0, 1], W[1, 0], W[2, 3], W[3, 2] = 30, 10, 5, 15
    elo, _ = B.fit_bradley_terry(W)
    assert elo[0] > elo[1] and elo[3] > elo[2] and elo[4] == pytest.approx(1000)
    assert elo[:2].mean() == pytest.approx(1000) and elo[2:4].mean() == pytest.approx(1000)


def test_all_votes_rule_fits_what_the_published_rule_leaves_out(tmp_path):
    f = tmp_path / "v.csv"
    pd.DataFrame([{"user": "u1", "input_code": "i", "model_a": "a", "model_b": "b", "winner": "model_a",
                   "is_strong": True, "juiceOptions": "[]", "juiceOtherReason": ""},
                  {"user": "u1", "input_code": "i", "model_a": "b", "model_b": "a", "winner": "model_b",
                   "is_strong": False, "juiceOptions": "[]", "juiceOtherReason": ""},
                  {"user": "u2", "input_code": "i", "model_a": "a", "model_b": "b", "winner": "model_b",
                   "is_strong": False, "juiceOptions": "[]", "juiceOtherReason": ""}]).to_csv(f, index=False)
    bt = B.read_battles(f)
    pub = B.analyze_battles(bt, 0, 42, "published", 0.05)
    every = B.analyze_battles(bt, 0, 42, "all_votes", 0.05)
    want = oracle_elo(pd.read_csv(f))
    assert pub["elo"]["a"]["elo"] == pytest.approx(want["a"]) == pytest.approx(1000)  # nobody won strongly as B
    assert not pub["elo"]["a"]["fitted"]
    # every vote: a won 4 + 2 of weight 8 against b: 10^(d/400) = 6 / 2
    assert every["elo"]["a"]["elo"] - every["elo"]["b"]["elo"] == pytest.approx(400 * math.log10(3), abs=1e-4)


@pytest.mark.skipif(not REAL.is_file(), reason="../shared/realdata/genea/battles_mismatch.csv is absent")
def test_real_mismatch_votes_through_import_and_analyze(tmp_path):
    study = tmp_path / "mm"
    run = [sys.executable, "-m", "tgt_dataset.cli"]
    r = subprocess.run(run + ["study", "import", f"results={REAL}", f"study={study}"], capture_output=True,
                       text=True)
    assert r.returncode == 0, r.stderr
    assert "imported 50 votes of 2 raters" in r.stdout
    r = subprocess.run(run + ["study", "analyze", f"study={study}", "elo_rounds=2000"], capture_output=True,
                       text=True)
    assert r.returncode == 0, r.stderr
    last = r.stdout.strip().splitlines()[-1]
    res = json.loads((study / "analysis" / "results.json").read_text())
    assert res["design"] == "mismatch"
    df = pd.read_csv(REAL)
    # matched shares counted independently
    for row in res["mismatch"]:
        s = row["system"]
        g = df[((df.model_a == s) & (df.model_b == s + "_Mismatched")) | ((df.model_b == s) &
                                                                           (df.model_a == s + "_Mismatched"))]
        won = np.where(g.winner == "model_a", g.model_a, np.where(g.winner == "model_b", g.model_b, ""))
        assert row["matched_wins"] == int((won == s).sum())
        assert row["mismatched_wins"] == int((won == s + "_Mismatched").sum())
        # the published split-ties win rate: weak 1 of 1, strong 2 of 2, tie 1/2 of 1
        mine = g.assign(w=np.where(g.winner == "tie", 0.5, np.where(g.is_strong, 2.0, 1.0) * (won == s)),
                        n=np.where(g.winner == "tie", 1.0, np.where(g.is_strong, 2.0, 1.0)))
        assert row["matched_win_rate"] == pytest.approx(mine.w.sum() / mine.n.sum())
    shares = {r["system"]: r["matched_share"] for r in res["mismatch"]}
    assert last.startswith("ranking: ")
    order = last[len("ranking: "):].split(" > ")
    assert sorted(order) == sorted(shares) and [shares[s] for s in order] == sorted(shares.values(), reverse=True)
    elo = json.loads((study / "analysis" / "elo.json").read_text())
    assert set(elo) == set(df.model_a) | set(df.model_b)
    assert all(set(v) == {"elo", "ci95"} for v in elo.values())
    report = (study / "analysis" / "report.md").read_text()
    assert "FitRhythmTiming" in report and "Matched against mismatched speech" in report


def test_battle_csv_import_and_analyze_writes_elo_json(tmp_path):
    f = synthetic_votes(tmp_path / "v.csv", 200, 5, 20, 5)
    study = tmp_path / "S"
    run = [sys.executable, "-m", "tgt_dataset.cli"]
    assert subprocess.run(run + ["study", "import", f"results={f}", f"study={study}"], capture_output=True,
                          text=True).returncode == 0
    r = subprocess.run(run + ["study", "analyze", f"study={study}", "elo_rounds=300"], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    elo = json.loads((study / "analysis" / "elo.json").read_text())
    want = oracle_elo(pd.read_csv(f))
    assert r.stdout.strip().splitlines()[-1] == "ranking: " + " > ".join(want.sort_values(ascending=False).index)
    for s, v in elo.items():
        assert v["elo"] == pytest.approx(want[s], abs=0.05)
        assert v["ci95"][0] <= v["elo"] <= v["ci95"][1]
    st = json.loads((study / "_stage.json").read_text())
    assert st["stage"] == "study_battles"
    # a second import into the same folder is refused (nothing the user had is overwritten)
    r = subprocess.run(run + ["study", "import", f"results={f}", f"study={study}"], capture_output=True, text=True)
    assert r.returncode != 0 and "exists" in (r.stderr + r.stdout)


@pytest.mark.parametrize("edit, message", [
    (lambda d: d.assign(winner=["model_c"] + list(d.winner[1:])), "line 2: winner is 'model_c'"),
    (lambda d: d.drop(columns=["winner"]), "no winner column"),
    (lambda d: d.assign(is_strong=[""] * len(d), winner="model_a"), "line 2: a decided vote (model_a) needs"),
    (lambda d: d.assign(model_b=d.model_a), "every vote compares a system with itself"),
    (lambda d: d.assign(is_strong=["maybe"] * len(d)), "line 2: is_strong is 'maybe'"),
])
def test_bad_battle_files_are_refused_with_the_line(tmp_path, edit, message):
    f = synthetic_votes(tmp_path / "v.csv", 20, 3, 4, 0, tie_share=0.0)
    edit(pd.read_csv(f)).to_csv(f, index=False)
    with pytest.raises(InputError, match=message.replace("(", r"\(").replace(")", r"\)")):
        B.read_battles(f)


def test_votes_of_a_system_against_itself_weigh_nothing_and_are_said(tmp_path, caplog):
    f = synthetic_votes(tmp_path / "v.csv", 40, 3, 5, 2)
    d = pd.read_csv(f)
    d.loc[3, "model_b"] = d.loc[3, "model_a"]
    d.to_csv(f, index=False)
    with caplog.at_level("WARNING"):
        bt = B.read_battles(f)
    assert len(bt) == 40 and "1 votes compare a system with itself (first: line 5" in caplog.text
    res = B.analyze_battles(bt, 0, 42, "published", 0.05)
    want = oracle_elo(pd.read_csv(f))  # the published fit skips such a vote
    assert all(res["elo"][s]["elo"] == pytest.approx(want[s], abs=0.05) for s in want.index)


def test_the_leaderboards_cell_forms(tmp_path):
    """Ties with is_strong empty, reasons as `{}` / `[]` / a JSON list (also on ties), own reasons as JSON strings
    (`"..."`, `""` for none): the forms of the leaderboard's files."""
    f = tmp_path / "v.csv"
    f.write_text("user,input_code,model_a,model_b,winner,is_strong,juiceOptions,juiceOtherReason\n"
                 'u1,t1,A,B,model_a,True,"[""MotionSmoothness""]",\n'
                 "u1,t2,B,C,tie,,{},\n"
                 'u1,t3,C,A,model_b,False,"[""MotionOther""]","""Right is stiff, oddly."""\n'
                 "u2,t3,A,C,tie,,[],\n"
                 'u2,t4,B,A,model_b,True,"[""MotionOther""]",""""""\n'
                 'u2,t5,C,B,tie,,"[""UnrealisticMotion""]",\n')
    bt = B.read_battles(f)
    assert bt["is_strong"].tolist() == [True, False, False, False, True, False]
    rc = B.reason_counts(bt)
    assert rc["overall"] == {"MotionOther": 2, "MotionSmoothness": 1, "UnrealisticMotion": 1}
    assert rc["other_reason_given"] == 1 and rc["votes_without_reason"] == 2
    assert B.other_reason(bt["juiceOtherReason"].iloc[2]) == "Right is stiff, oddly."


def test_import_says_what_is_wrong_with_a_missing_or_partial_file(tmp_path):
    run = [sys.executable, "-m", "tgt_dataset.cli", "study", "import"]
    r = subprocess.run(run + [f"results={tmp_path / 'nope.csv'}", f"study={tmp_path / 'S'}"], capture_output=True,
                       text=True)
    assert r.returncode != 0 and "nope.csv: the results file is missing" in r.stderr
    f = tmp_path / "half.csv"
    f.write_text("user,model_a\nu1,A\n")
    r = subprocess.run(run + [f"results={f}", f"study={tmp_path / 'S'}"], capture_output=True, text=True)
    assert r.returncode != 0 and "half.csv: not a battle CSV (expected the columns user,input_code" in r.stderr
    assert not (tmp_path / "S").exists()
