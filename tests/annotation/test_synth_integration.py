"""The whole crowd workflow on `tgt synth` output, whose workers' true reliabilities and types are known."""

from __future__ import annotations

import json

import numpy as np
import pandas as pd
import pytest

from annotation.evaluate import boundary_errors, boundary_summary, label_accuracy, reliability_recovery
from tgt_dataset.cli import run
from tgt_dataset.corpus import read_corpus

pytestmark = pytest.mark.slow


@pytest.fixture(scope="module")
def synth(tmp_path_factory):
    pytest.importorskip("tgt_dataset.synth.stage")
    out = tmp_path_factory.mktemp("synth") / "synth"
    run(["synth", f"out={out}", "talks=3", "seed=0"])
    return out


def test_import_and_aggregate_synthetic_crowd(synth, tmp_path, capsys):
    results = synth / "mturk" / "batch_results.csv"
    ann = tmp_path / "ann"
    run(["annotate", "import", f"results={results}", f"out={ann}"])
    line = capsys.readouterr().out.strip().splitlines()[-1]
    n = len(pd.read_csv(results))
    assert line.startswith(f"imported {n} assignments from ")
    j = pd.read_parquet(ann / "judgements.parquet")
    assert j["assignment"].nunique() == n
    truth_workers = json.loads((synth / "truth" / "workers.json").read_text())["workers"]
    # our attention scores (100 Hz frames) match the simulator's own within a frame's worth
    att = j[j["attention"]].drop_duplicates("assignment")
    for w, scores in att.groupby("worker")["attention_score"]:
        assert np.allclose(sorted(scores), sorted(truth_workers[w]["attention_agreement"]), atol=0.02)
    workers = pd.read_parquet(ann / "workers.parquet").set_index("worker")
    for w, t in truth_workers.items():
        if t["spammer"] and w in workers.index:
            assert workers.loc[w, "filtered"]

    corpus = synth / "corpus"
    tw = pd.read_parquet(synth / "truth" / "words.parquet").rename(columns={"segment": "clip"})
    tg = pd.read_parquet(synth / "truth" / "gestures.parquet")
    seg_start = read_corpus(corpus).segments_df.set_index("id")["start"]
    tg = tg.assign(clip=tg["segment"], start=tg["start"] - tg["segment"].map(seg_start),
                   end=tg["end"] - tg["segment"].map(seg_start))
    acc = {}
    for m in ("majority", "dawid_skene", "one_coin"):
        out = tmp_path / m
        run(["annotate", "aggregate", f"annotations={ann}", f"corpus={corpus}", f"out={out}", f"method={m}",
             "include_filtered=true", "frames=false"])
        wl = pd.read_parquet(out / "word_labels.parquet").merge(tw[["clip", "index", "type"]], on=["clip", "index"])
        acc[m] = label_accuracy(wl["label"], wl["type"])["accuracy"]
        b = boundary_summary(boundary_errors(pd.read_parquet(out / "consensus_gestures.parquet"), tg))
        assert b["matched"] > 0.8 and b["median_ms"] < 150
        est = json.loads((out / "workers_estimated.json").read_text())["workers"]
        names = sorted(est)
        rec = reliability_recovery(np.array([est[w]["confusion"] for w in names]),
                                   np.array([truth_workers[w]["confusion"] for w in names]))
        if m == "dawid_skene":  # 11 workers: a loose bound; the benchmark measures recovery at scale
            assert rec["accuracy_correlation"] > 0.6
    assert acc["dawid_skene"] >= acc["majority"]
    assert acc["dawid_skene"] > 0.7
