"""Aggregation at TED Gesture-Type scale: 13,714 gestures, 3-5 workers each, on a simulated crowd with known
answers (annotation.simulate). Times each step and scores each method, with and without spammers.

    python benchmarks/bench_aggregate.py [--gestures 13714] [--workers 300] [--spammers 0.1] [--seed 0]
"""

from __future__ import annotations

import argparse
import time

import numpy as np
import pandas as pd

from annotation.aggregate import METHODS, aggregate
from annotation.consensus import ClipAnswers, build_consensus
from annotation.evaluate import boundary_errors, boundary_summary, label_accuracy, reliability_recovery
from annotation.simulate import random_confusions, simulate_labels, true_gestures, worker_spans


def make_batch(n_gestures: int, n_workers: int, spammers: float, rng: np.random.Generator):
    conf = random_confusions(n_workers, 3, rng, accuracy=(0.6, 0.95), spammers=spammers)
    activity = rng.pareto(1.5, n_workers) + 0.2  # a few prolific workers, many occasional ones
    activity /= activity.sum()
    clips, truth, words_truth = [], [], []
    total = 0
    while total < n_gestures:
        c = len(clips)
        d = float(rng.uniform(6.0, 14.0))
        tg = true_gestures(d, rng)[: n_gestures - total]
        if not tg:
            continue
        total += len(tg)
        n_words = int(d * 2.5)
        wt = np.sort(rng.uniform(0, d, (n_words, 2)), axis=1)
        ws = rng.choice(n_workers, int(rng.integers(3, 6)), replace=False, p=activity)
        clips.append(ClipAnswers(f"c{c}", d, [f"w{j}" for j in ws],
                                 [worker_spans(tg, conf[j], rng, 0.12, duration=d, word_times=wt) for j in ws], wt, 25.0))
        truth += [{"clip": f"c{c}", "start": g.start, "end": g.end, "type": g.type} for g in tg]
        mid = wt.mean(axis=1)
        words_truth += [{"clip": f"c{c}", "index": k, "type": next((g.type for g in tg if g.start <= m < g.end), "")}
                        for k, m in enumerate(mid)]
    return clips, pd.DataFrame(truth), pd.DataFrame(words_truth), conf


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--gestures", type=int, default=13714)
    ap.add_argument("--workers", type=int, default=300)
    ap.add_argument("--spammers", type=float, default=0.1)
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args()
    rows = []
    for spam in (0.0, args.spammers):
        rng = np.random.default_rng(args.seed)
        t = time.perf_counter()
        clips, truth, wtruth, conf = make_batch(args.gestures, args.workers, spam, rng)
        t_sim = time.perf_counter() - t
        n_j = sum(len(s) for c in clips for s in c.spans)
        print(f"spammers {spam:.0%}: {len(clips)} clips, {len(truth)} true gestures, {n_j} worker spans "
              f"(simulated in {t_sim:.1f} s)")
        for m in METHODS:
            t = time.perf_counter()
            res = build_consensus(clips, m, frames=True)
            t_all = time.perf_counter() - t
            b = boundary_summary(boundary_errors(res.gestures, truth))
            wl = res.words.merge(wtruth, on=["clip", "index"])
            wacc = label_accuracy(wl["label"], wl["type"])["accuracy"]
            idx = [int(w[1:]) for w in res.workers]
            rec = reliability_recovery(res.levels["gesture"].confusion, conf[idx])
            rows.append({"spammers": f"{spam:.0%}", "method": m, "consensus_s": round(t_all, 2),
                         "gestures": len(res.gestures), "type_acc": round(b["type_accuracy_matched"], 4),
                         "word_acc": round(wacc, 4), "boundary_median_ms": round(b["median_ms"], 1),
                         "boundary_mean_ms": round(b["mean_ms"], 1), "matched": round(b["matched"], 4),
                         "reliability_r": round(rec["accuracy_correlation"], 3),
                         "em_iter": res.levels["gesture"].n_iter})
        # the bare label aggregation on the true gestures as items (no boundary step)
        gi, gw, gl = simulate_labels(truth["type"].map({"Beat": 0, "Imagistic": 1, "No-Gesture": 2}).to_numpy(),
                                     conf, (3, 5), rng)
        for m in METHODS:
            t = time.perf_counter()
            agg = aggregate(m, gi, gw, gl, len(truth), args.workers, 3)
            dt = time.perf_counter() - t
            acc = float((agg.labels == truth["type"].map({"Beat": 0, "Imagistic": 1, "No-Gesture": 2})).mean())
            rows.append({"spammers": f"{spam:.0%}", "method": f"{m} (labels only)", "consensus_s": round(dt, 3),
                         "gestures": len(truth), "type_acc": round(acc, 4), "em_iter": agg.n_iter,
                         "reliability_r": round(reliability_recovery(agg.confusion, conf)["accuracy_correlation"], 3)})
    df = pd.DataFrame(rows).astype(object).fillna("")
    print()
    print(df.to_string(index=False))


if __name__ == "__main__":
    main()
