"""Worker filters: each rule, and that nothing is dropped."""

from __future__ import annotations

import numpy as np
import pandas as pd

from annotation.workers import FilterParams, filter_assignments, filter_report


def table():
    rows = [  # worker, status, work time, rate, approved, duration, attention score, answer problem
        ("good", "Approved", 60, 0.99, 500, 10, np.nan, ""),
        ("good", "Submitted", 3, 0.99, 500, 10, np.nan, ""),  # implausibly fast
        ("good", "Submitted", 60, 0.99, 500, 10, 0.9, ""),
        ("new", "Submitted", 60, 1.0, 20, 10, np.nan, ""),
        ("low", "Submitted", 60, 0.85, 900, 10, np.nan, ""),
        ("spam", "Rejected", 60, 0.95, 300, 10, 0.2, ""),
        ("spam", "Submitted", 60, 0.95, 300, 10, 0.9, ""),
        ("blank", "Submitted", 60, np.nan, np.nan, np.nan, np.nan, "answer is not JSON"),
    ]
    df = pd.DataFrame(rows, columns=["worker", "status", "work_time_s", "approval_rate", "approved", "duration",
                                     "attention_score", "answer_problem"])
    df["approval_total"] = df["approved"]
    df["assignment"] = [f"A{i}" for i in range(len(df))]
    df["hit"] = "H"
    df["clip"] = "c"
    return df


def test_rules():
    a, w = filter_assignments(table(), FilterParams())
    assert len(a) == 8  # nothing dropped
    r = dict(zip(a["assignment"], a["filter_reason"]))
    assert r["A0"] == "" and r["A2"] == ""
    assert r["A1"].startswith("work_time")
    assert "approved_tasks (20 <= 100)" in r["A3"]
    assert "approval_rate (85% <= 90%)" in r["A4"]
    assert "attention (failed 1 of 2)" in r["A5"] and "rejected" in r["A5"]
    assert "attention" in r["A6"]  # the whole worker is filtered
    assert r["A7"] == "answer (answer is not JSON)"  # blank history is not judged, the bad answer is
    ws = w.set_index("worker")
    assert not ws.loc["good", "filtered"] and ws.loc["good", "filtered_assignments"] == 1
    assert ws.loc["spam", "filtered"] and ws.loc["spam", "attention_checks"] == 2 and ws.loc["spam", "attention_passed"] == 1
    report = filter_report(a, w, FilterParams(), "batch.csv", ["a note"])
    assert "| spam |" in report and "a note" in report and "work_time" in report


def test_policy_options():
    p = FilterParams(attention_rule="mean", attention_min_agreement=0.5, min_approved=0, min_approval_rate=0.0,
                     attention_missing="fail", min_work_time_s=0, min_work_time_ratio=0, drop_rejected=False)
    a, w = filter_assignments(table(), p)
    ws = w.set_index("worker")
    assert not ws.loc["spam", "filtered"] and not ws.loc["good", "filtered"]  # mean scores 0.55 and 0.9
    assert ws.loc["new", "reason"] == "attention (no check answered)"
    assert a.loc[a["worker"] == "good", "filtered"].sum() == 0  # no work-time rule, no rejection rule
