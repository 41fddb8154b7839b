"""Worker filters and the report of who was filtered and why.

The paper kept workers with more than 100 approved tasks, an approval rate over 90% and a passed attention
check. We add per-assignment checks: rejected assignments, implausibly short work (less than the clip
takes to watch), unreadable answers. Nothing is deleted: every assignment keeps a `filtered` flag and the
reasons, so a different policy can be applied later from the same import.

Note: the `LifetimeApprovalRate` cell of a results file counts the worker's history with *this requester*
(MTurk's own qualifications see their whole history), so on a new project many good workers have few
approved tasks; set `min_approved` accordingly or use MTurk qualifications at publish time.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pandas as pd

from tgt_dataset.errors import TgtError
from tgt_dataset.input_guard import md_escape


@dataclass(frozen=True)
class FilterParams:
    min_approved: int = 100  # keep workers with MORE than this many approved tasks (blank: not judged)
    min_approval_rate: float = 0.90  # keep workers with a lifetime approval rate OVER this (blank: not judged)
    attention_min_agreement: float = 0.6  # frame-level type agreement needed to pass one attention clip
    attention_rule: str = "all"  # all: pass every attention clip answered; mean: mean score over them
    attention_missing: str = "pass"  # pass | fail: the verdict for a worker who answered no attention clip
    min_work_time_s: float = 5.0  # an assignment done faster than this is implausible
    min_work_time_ratio: float = 1.0  # ... or faster than this many times the clip's duration
    drop_rejected: bool = True  # assignments the requester rejected are filtered

    def __post_init__(self):
        if self.attention_rule not in ("all", "mean"):
            raise TgtError(f"attention_rule must be 'all' or 'mean', got {self.attention_rule!r}")
        if self.attention_missing not in ("pass", "fail"):
            raise TgtError(f"attention_missing must be 'pass' or 'fail', got {self.attention_missing!r}")


WORKER_COLUMNS = ["worker", "assignments", "approved", "approval_total", "approval_rate", "attention_checks",
                  "attention_passed", "attention_mean", "median_work_time_s", "filtered", "filtered_assignments",
                  "reason"]


def filter_assignments(a: pd.DataFrame, p: FilterParams) -> tuple[pd.DataFrame, pd.DataFrame]:
    """`a`: one row per assignment with worker, status, work_time_s, approval_rate, approved, approval_total,
    duration (clip seconds, NaN if unknown), attention_score (NaN unless an attention clip), answer_problem.
    Returns (a + `filtered`, `filter_reason`), and one row per worker (WORKER_COLUMNS)."""
    a = a.copy()
    reasons = [[] for _ in range(len(a))]

    # worker-level: approval history (the latest numbers a worker's rows show) and attention checks
    g = a.groupby("worker", sort=True)
    hist = g.agg(approved=("approved", "max"), approval_total=("approval_total", "max"),
                 approval_rate=("approval_rate", "min"))
    att = a[a["attention_score"].notna()]
    att_g = att.groupby("worker")["attention_score"]
    checks = att_g.size().reindex(hist.index, fill_value=0)
    passed = att.assign(ok=att["attention_score"] >= p.attention_min_agreement).groupby("worker")["ok"].sum() \
        .reindex(hist.index, fill_value=0)
    mean = att_g.mean().reindex(hist.index)
    worker_reasons: dict[str, list[str]] = {w: [] for w in hist.index}
    for w, r in hist.iterrows():
        if np.isfinite(r.approved) and r.approved <= p.min_approved:
            worker_reasons[w].append(f"approved_tasks ({int(r.approved)} <= {p.min_approved})")
        if np.isfinite(r.approval_rate) and r.approval_rate <= p.min_approval_rate:
            worker_reasons[w].append(f"approval_rate ({r.approval_rate:.0%} <= {p.min_approval_rate:.0%})")
        n = int(checks[w])
        if n == 0:
            if p.attention_missing == "fail":
                worker_reasons[w].append("attention (no check answered)")
        elif p.attention_rule == "all" and passed[w] < n:
            worker_reasons[w].append(f"attention (failed {n - int(passed[w])} of {n})")
        elif p.attention_rule == "mean" and mean[w] < p.attention_min_agreement:
            worker_reasons[w].append(f"attention (mean score {mean[w]:.2f} < {p.attention_min_agreement})")

    for i, r in enumerate(a.itertuples(index=False)):
        reasons[i] += worker_reasons[r.worker]
        if p.drop_rejected and r.status == "Rejected":
            reasons[i].append("rejected (by the requester)")
        wt = r.work_time_s
        if np.isfinite(wt):
            floor = p.min_work_time_s
            if np.isfinite(r.duration):
                floor = max(floor, p.min_work_time_ratio * r.duration)
            if wt < floor:
                reasons[i].append(f"work_time ({wt:.0f} s < {floor:.0f} s)")
        if r.answer_problem:
            reasons[i].append(f"answer ({r.answer_problem})")
    a["filtered"] = [bool(x) for x in reasons]
    a["filter_reason"] = ["; ".join(x) for x in reasons]

    workers = pd.DataFrame({
        "worker": hist.index.astype(str),
        "assignments": g.size().to_numpy(),
        "approved": hist["approved"].to_numpy(), "approval_total": hist["approval_total"].to_numpy(),
        "approval_rate": hist["approval_rate"].to_numpy(),
        "attention_checks": checks.to_numpy().astype(np.int64),
        "attention_passed": passed.to_numpy().astype(np.int64),
        "attention_mean": mean.to_numpy(dtype=float),
        "median_work_time_s": g["work_time_s"].median().to_numpy(),
        "filtered": [bool(worker_reasons[w]) for w in hist.index],
        "filtered_assignments": a.groupby("worker")["filtered"].sum().reindex(hist.index).to_numpy().astype(np.int64),
        "reason": ["; ".join(worker_reasons[w]) for w in hist.index],
    }, columns=WORKER_COLUMNS)
    return a, workers


def filter_report(a: pd.DataFrame, workers: pd.DataFrame, p: FilterParams, source: str, notes: list[str]) -> str:
    """A markdown report: totals, each rule and how many it caught, filtered workers with reasons,
    individually filtered assignments of otherwise kept workers."""
    e = md_escape  # every value that comes from the file is escaped (no HTML, no broken tables)
    lines = [f"# Import report: {e(source, None)}", "",
             f"- assignments: {len(a)} ({int(a['filtered'].sum())} filtered, {int((~a['filtered']).sum())} kept)",
             f"- workers: {len(workers)} ({int(workers['filtered'].sum())} filtered as workers)",
             f"- HITs: {a['hit'].nunique()}", ""]
    lines += ["## Rules", "",
              f"- more than {p.min_approved} approved tasks; approval rate over {p.min_approval_rate:.0%} "
              "(blank history cells are not judged)",
              f"- attention checks: agreement >= {p.attention_min_agreement} on {p.attention_rule} answered "
              f"(no check answered: {p.attention_missing})",
              f"- work time at least max({p.min_work_time_s:g} s, {p.min_work_time_ratio:g} x clip duration)",
              f"- rejected assignments filtered: {p.drop_rejected}", ""]
    counts: dict[str, int] = {}
    for r in a["filter_reason"]:
        for part in filter(None, r.split("; ")):
            key = part.split(" (")[0]
            counts[key] = counts.get(key, 0) + 1
    if counts:
        lines += ["## Assignments caught per rule (an assignment can be caught by several)", "",
                  "| rule | assignments |", "|---|---|"]
        lines += [f"| {e(k)} | {v} |" for k, v in sorted(counts.items(), key=lambda kv: -kv[1])]
        lines.append("")
    fw = workers[workers["filtered"]]
    lines += [f"## Filtered workers ({len(fw)})", ""]
    if len(fw):
        lines += ["| worker | assignments | approved | rate | attention passed | reason |", "|---|---|---|---|---|---|"]
        for r in fw.itertuples(index=False):
            rate = f"{r.approval_rate:.0%}" if np.isfinite(r.approval_rate) else ""
            appr = f"{int(r.approved)}" if np.isfinite(r.approved) else ""
            lines.append(f"| {e(r.worker)} | {r.assignments} | {appr} | {rate} | "
                         f"{r.attention_passed}/{r.attention_checks} | {e(r.reason, None)} |")
        lines.append("")
    kept = set(workers.loc[~workers["filtered"], "worker"])
    single = a[a["filtered"] & a["worker"].isin(kept)]
    lines += [f"## Assignments filtered individually ({len(single)})", ""]
    if len(single):
        lines += ["| assignment | worker | clip | reason |", "|---|---|---|---|"]
        lines += [f"| {e(r.assignment)} | {e(r.worker)} | {e(r.clip)} | {e(r.filter_reason, None)} |"
                  for r in single.itertuples(index=False)]
        lines.append("")
    if notes:
        lines += ["## Notes", ""] + [f"- {e(n, None)}" for n in notes] + [""]
    return "\n".join(lines)
