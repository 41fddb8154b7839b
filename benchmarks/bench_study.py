"""Elo intervals of a pairwise study: the rater bootstrap of `tgt study analyze` (one matrix product and one
batched Bradley-Terry solve for all rounds) against a plain refit per round (scikit-learn's logistic regression
on the round's resampled votes, the published script's way), on synthetic votes, with the largest difference.

    .venv/bin/python benchmarks/bench_study.py --votes 500 --systems 8 --raters 50 --rounds 10000 --plain-rounds 200
"""

from __future__ import annotations

import argparse
import math
import sys
import tempfile
import time
import warnings
from pathlib import Path

import numpy as np
import pandas as pd

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests" / "study"))

from evaluation.study import battles as B  # noqa: E402


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--votes", type=int, default=500)
    ap.add_argument("--systems", type=int, default=8)
    ap.add_argument("--raters", type=int, default=50)
    ap.add_argument("--rounds", type=int, default=10000)
    ap.add_argument("--plain-rounds", type=int, default=200, help="rounds refitted plainly (timed, extrapolated)")
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args()
    from test_battles import oracle_bootstrap, synthetic_votes

    with tempfile.TemporaryDirectory() as d:
        f = synthetic_votes(Path(d) / "votes.csv", args.votes, args.systems, args.raters, args.seed)
        battles = B.read_battles(f)
        raw = pd.read_csv(f)
    rows = []
    for rule in B.RULES:
        t0 = time.perf_counter()
        t = B.vote_tables(battles)
        boot, bad, _ = B.bootstrap_elo(t, args.rounds, 42, rule)
        rows.append((f"tgt ({rule})", args.rounds, time.perf_counter() - t0, bad))
    t = B.vote_tables(battles)
    ours, _, _ = B.bootstrap_elo(t, args.plain_rounds, 42, "published")
    t0 = time.perf_counter()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        plain = oracle_bootstrap(raw, args.plain_rounds).reindex(columns=t.systems).to_numpy()
    dt = time.perf_counter() - t0
    diff = float(np.nanmax(np.abs(plain - ours)))
    same_nan = bool(np.array_equal(np.isnan(plain), np.isnan(ours)))
    print(f"{args.votes} votes, {args.systems} systems, {len(t.users)} raters; bootstrap over raters, seed 42")
    print(f"{'method':<28}{'rounds':>8}{'seconds':>10}{'s / 10k rounds':>16}")
    for name, n, s, _ in rows:
        print(f"{name:<28}{n:>8}{s:>10.2f}{s * 10000 / n:>16.2f}")
    print(f"{'plain refit per round':<28}{args.plain_rounds:>8}{dt:>10.2f}{dt * 10000 / args.plain_rounds:>16.1f}")
    print(f"largest |difference| over the {args.plain_rounds} common rounds: {diff:.4f} Elo; "
          f"same rounds unrated: {same_nan}")
    assert math.isfinite(diff)


if __name__ == "__main__":
    main()
