"""The three commands end to end through the `tgt` CLI on a simulated crowd (known answers) and on the
shared real MTurk batches."""

from __future__ import annotations

import csv
import json
import pickle

import numpy as np
import pandas as pd
import pytest

from annotation.evaluate import boundary_errors, boundary_summary, label_accuracy, reliability_recovery
from tgt_dataset.cli import run
from tgt_dataset.corpus import read_corpus
from tgt_dataset.errors import ArtifactExistsError, TgtError


def tgt(capsys, *args) -> str:
    run(list(args))
    return capsys.readouterr().out.strip().splitlines()[-1]


def test_import_keeps_every_assignment_and_filters(crowd, tmp_path, capsys):
    out = tmp_path / "annotations"
    line = tgt(capsys, "annotate", "import", f"results={crowd.results}", f"out={out}")
    n_rows = len(pd.read_csv(crowd.results))
    j = pd.read_parquet(out / "judgements.parquet")
    w = pd.read_parquet(out / "workers.parquet")
    n_filtered = j.drop_duplicates("assignment")["filtered"].sum()
    assert line == f"imported {n_rows} assignments from {len(crowd.workers)} workers, {n_filtered} filtered"
    assert j["assignment"].nunique() == n_rows
    ws = w.set_index("worker")
    assert ws.loc[crowd.new_worker, "filtered"] and "approved_tasks" in ws.loc[crowd.new_worker, "reason"]
    assert ws.loc[crowd.low_rate_worker, "filtered"] and "approval_rate" in ws.loc[crowd.low_rate_worker, "reason"]
    for s in crowd.spammers:  # random answers fail the attention checks
        assert ws.loc[s, "filtered"] and "attention" in ws.loc[s, "reason"]
    assert (j.loc[j["attention"], "attention_score"].notna()).all()  # the gold was found beside the results
    report = (out / "report.md").read_text()
    assert "Filtered workers" in report and crowd.spammers[0] in report
    with pytest.raises(ArtifactExistsError):
        run(["annotate", "import", f"results={crowd.results}", f"out={out}"])


def test_aggregate_beats_majority_and_recovers_reliabilities(crowd, imported, tmp_path, capsys):
    word_acc, rel = {}, {}
    for method in ("majority", "dawid_skene", "one_coin"):
        out = tmp_path / method
        line = tgt(capsys, "annotate", "aggregate", f"annotations={imported}", f"corpus={crowd.corpus}",
                   f"out={out}", f"method={method}", "include_filtered=true", "frames=false")
        assert line.startswith("aggregated ") and f"with {method}" in line
        wl = pd.read_parquet(out / "word_labels.parquet").merge(crowd.word_truth, on=["clip", "index"])
        word_acc[method] = label_accuracy(wl["label"], wl["type"])["accuracy"]
        est = json.loads((out / "workers_estimated.json").read_text())["workers"]
        names = sorted(est)
        e = np.array([est[n]["confusion"] for n in names])
        t = crowd.confusion[[crowd.workers.index(n) for n in names]]
        rel[method] = reliability_recovery(e, t)["accuracy_correlation"]
        if method == "dawid_skene":
            b = boundary_summary(boundary_errors(pd.read_parquet(out / "consensus_gestures.parquet"), crowd.truth))
            assert b["matched"] > 0.85 and b["median_ms"] < 100
    assert word_acc["dawid_skene"] >= word_acc["majority"] + 0.01  # with spammers in (include_filtered)
    assert rel["dawid_skene"] > 0.8  # spammers are found


def test_aggregate_writes_an_annotated_corpus(crowd, imported, tmp_path, capsys):
    out = tmp_path / "annotated"
    tgt(capsys, "annotate", "aggregate", f"annotations={imported}", f"corpus={crowd.corpus}", f"out={out}")
    c = read_corpus(out)
    g = c.gestures_df
    assert len(g) and set(g["source"]) == {"crowd:dawid_skene"}
    assert g["id"].is_unique
    seg = c.segments_df.set_index("id")
    starts = seg.loc[g["segment"], "start"].to_numpy()
    assert (g["start"].to_numpy() >= starts - 1e-6).all()  # video seconds, not clip seconds
    img = g[g["type"] == "Imagistic"]
    assert len(img) and img["words"].map(len).gt(0).all()
    assert len(c.segment_ids) == len(read_corpus(crowd.corpus).segment_ids) and c.has_poses(c.segment_ids[0])
    agreement = json.loads((out / "agreement.json").read_text())
    for level in ("gesture", "word", "frame"):
        assert -1 <= agreement[level]["fleiss_kappa"] <= 1 and set(agreement[level]["per_type"]) == {"Beat", "Imagistic", "No-Gesture"}
        assert agreement[level]["per_worker"]
    d = pickle.loads((out / "ted_gesture_type.pickle").read_bytes())
    assert set(d) == {"vid_id", "gesture_id", "gesture_type", "start_frame_no", "end_frame_no", "text", "remark",
                      "word_timestamp", "skeletons"}
    assert len({len(v) for v in d.values()}) == 1 and len(d["gesture_id"]) == len(g)
    k = 0
    assert d["skeletons"][k].shape[1:] == (25, 3)
    assert d["skeletons"][k].shape[0] == d["end_frame_no"][k] - d["start_frame_no"][k]
    keep = tmp_path / "kept"
    tgt(capsys, "annotate", "aggregate", f"annotations={imported}", f"corpus={crowd.corpus}", f"out={keep}",
        "keep_gestures=true", "method=majority", "frames=false")
    assert set(read_corpus(keep).gestures_df["source"]) == {"ground_truth", "crowd:majority"}


def test_pickle_reads_back_through_the_ingest(crowd, imported, tmp_path, capsys):
    ingest = pytest.importorskip("tgt_dataset.ingest.ted_gesture_type")
    out = tmp_path / "annotated"
    tgt(capsys, "annotate", "aggregate", f"annotations={imported}", f"corpus={crowd.corpus}", f"out={out}", "frames=false")
    d = ingest.read_release(out / "ted_gesture_type.pickle")
    g = read_corpus(out).gestures_df.sort_values(["segment", "start"])
    assert sorted(d["gesture_type"]) == sorted(g["type"])
    starts = np.sort(np.array(d["start_frame_no"]) / 25.0)
    assert np.allclose(starts, np.sort(g["start"].to_numpy()), atol=0.021)
    remarks = {r for r in d["remark"] if r}
    assert remarks == {" ".join(w) for w in g.loc[g["type"] == "Imagistic", "words"]}


def test_categorical_aggregate_on_a_plain_batch(tmp_path, capsys):
    p = tmp_path / "batch.csv"
    rng = np.random.default_rng(0)
    truth = rng.choice(["cat", "dog", "bird"], 200)
    acc = {"W1": 0.9, "W2": 0.85, "W3": 0.8, "S1": 1 / 3, "S2": 1 / 3}
    with open(p, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["HITId", "AssignmentId", "WorkerId", "AssignmentStatus", "Input.img", "Answer.animal"])
        k = 0
        for i, t in enumerate(truth):
            for wk in rng.choice(list(acc), 3, replace=False):
                lab = t if rng.random() < acc[wk] else rng.choice(["cat", "dog", "bird"])
                w.writerow([f"H{i}", f"A{k}", wk, "Submitted", f"img{i}.jpg", lab])
                k += 1
    res = {}
    for m in ("majority", "dawid_skene"):
        out = tmp_path / f"{m}.csv"
        line = tgt(capsys, "annotate", "aggregate", f"results={p}", "item=img", "answer=animal", f"method={m}", f"out={out}")
        assert line == f"aggregated 200 items (200 labelled) with {m} -> {out}"
        df = pd.read_csv(out)
        assert list(df.columns) == ["item", "label", "confidence"] and df["confidence"].between(0, 1).all()
        res[m] = (df["label"].to_numpy() == truth).mean()
    assert res["dawid_skene"] > res["majority"]
    with pytest.raises(TgtError, match="must be a .csv"):
        run(["annotate", "aggregate", f"results={p}", "item=img", "answer=animal", f"out={tmp_path / 'x'}"])


@pytest.mark.realdata
def test_real_batches_import_and_aggregate(mturk_dir, tmp_path, capsys):
    fe = mturk_dir / "FacialExpression_Batch_4350992_batch_results.csv"
    line = tgt(capsys, "annotate", "import", f"results={fe}", f"out={tmp_path / 'fe'}")
    assert line.startswith("imported 2100 assignments from 73 workers, ")
    j = pd.read_parquet(tmp_path / "fe" / "judgements.parquet")
    assert len(j) == 2100 and j["answer"].map(lambda a: "category.label" in json.loads(a)).all()
    # Gold: the image folder names the posed expression. The default method must do at least as well as
    # majority vote (averaged over tie-breaking seeds).
    raw = pd.read_csv(fe)
    gold = dict(zip(raw["Input.image_url"], raw["Input.image_url"].str.split("/").str[-2]))
    acc = {}
    for m, seeds in (("majority", range(5)), ("dawid_skene", [0])):
        scores = []
        for s in seeds:
            out = tmp_path / f"fe_{m}_{s}.csv"
            tgt(capsys, "annotate", "aggregate", f"results={fe}", "item=image_url", "answer=category.label",
                f"method={m}", f"out={out}", f"seed={s}")
            df = pd.read_csv(out)
            assert len(df) == 700
            scores.append((df["label"] == df["item"].map(gold)).mean())
        acc[m] = float(np.mean(scores))
    assert acc["dawid_skene"] >= acc["majority"]
    assert acc["majority"] > 0.4  # far above chance (1/7): labels and items line up

    cis = mturk_dir / "transparentCIS_pilot_qs3_output.csv"
    line = tgt(capsys, "annotate", "import", f"results={cis}", f"out={tmp_path / 'cis'}")
    assert line.startswith("imported 5 assignments from 5 workers, ")
    out = tmp_path / "cis.csv"
    tgt(capsys, "annotate", "aggregate", f"results={cis}", "item=HITId", "answer=Answer.coherence_1", f"out={out}")
    df = pd.read_csv(out)
    assert len(df) == 2 and df["label"].str.startswith("option_").all()


def test_bad_options_fail_loudly(crowd, imported, tmp_path):
    with pytest.raises(TgtError, match="method must be one of"):
        run(["annotate", "aggregate", f"annotations={imported}", f"corpus={crowd.corpus}", "method=mace",
             f"out={tmp_path / 'x'}"])
    with pytest.raises(TgtError, match="expected a `tgt annotate import` artifact"):
        run(["annotate", "aggregate", f"annotations={crowd.corpus}", f"corpus={crowd.corpus}", f"out={tmp_path / 'y'}"])
    with pytest.raises(TgtError, match=r"unknown option\(s\) filters\.bogus; accepted: .*filters\.min_approved"):
        run(["annotate", "import", f"results={crowd.results}", f"out={tmp_path / 'z'}", "+filters.bogus=1"])
