"""`tgt study import`: MTurk results of a rating study -> one row per rating (or choice), the attention checks
scored, the worker filters of `tgt annotate import` (annotation/workers.py) applied with the checks as the
attention score, and a report listing every exclusion with its reason."""

from __future__ import annotations

import json
import logging

import numpy as np
import pandas as pd

from tgt_dataset.errors import InputError
from tgt_dataset.input_guard import excerpt, md_escape

from annotation.mturk import FrameBuilder, assignments, read_batch

from .page import ANSWER_FIELD

log = logging.getLogger(__name__)

RATING_COLUMNS = {"assignment": "str", "hit": "str", "worker": "str", "session": "str", "page": "str",
                  "page_kind": "str", "item": "str", "stimulus": "str", "system": "str", "kind": "str",
                  "rating": "float", "choice": "str", "strength": "str", "reasons": "str", "other_reason": "str",
                  "filtered": "bool", "filter_reason": "str"}
# strength: pairwise five-level "strong" (clearly) | "weak" (slightly) | "" (equal, three-level, parallel);
# reasons: a JSON list of the chosen reason values ("[]" when none); other_reason: the free text
CHECK_COLUMNS = {"assignment": "str", "worker": "str", "page": "str", "check": "str", "stimulus": "str",
                 "expected": "str", "answered": "str", "passed": "bool"}


def _parse(text: str, key: dict, session: str) -> tuple[dict, str]:
    """The answer's pages and a problem ("" when it is usable)."""
    try:
        ans = json.loads(text)
    except RecursionError:
        return {}, "unreadable JSON (nested too deeply)"
    except ValueError:
        return {}, "unreadable JSON" if str(text).strip() else "empty"
    if not isinstance(ans, dict) or not isinstance(ans.get("pages"), dict):
        return {}, "no pages in the answer"
    if session and str(ans.get("session", session)) != session:
        return {}, f"answer of session {excerpt(str(ans.get('session')), 30)}, not {session}"
    return ans["pages"], ""


def _pair_answer(key: dict, page: str, got: dict, c: str, shown) -> tuple[dict, str]:
    """The five-level answer's strength, reasons and other reason, or a problem (an answer whose level and choice
    disagree, or with reasons not on the page)."""
    from .pairwise_votes import EQUAL, LEVELS, OTHER_REASON_MAX, key_answers, key_reasons, strength_of

    if key_answers(key) != "five":
        return {"strength": "", "reasons": "[]", "other_reason": ""}, ""
    level = got.get("level")
    if level not in LEVELS:
        return {}, f"page {page}: level {excerpt(str(level), 24)} is not one of {', '.join(LEVELS)}"
    order = list(shown) if shown else list(key["pages"][page]["stimuli"])
    want = "none" if level == EQUAL else order[0 if level.startswith("Left") else 1]
    if shown and c != want or not shown and (c == "none") != (level == EQUAL):
        return {}, f"page {page}: level {level} disagrees with the choice"
    reasons = got.get("reasons", [])
    allowed = key_reasons(key)
    if not isinstance(reasons, list) or not all(isinstance(r, str) for r in reasons):
        return {}, f"page {page}: reasons must be a list of reason values"
    unknown = [r for r in reasons if r not in allowed]
    if unknown:
        return {}, f"page {page}: reason {excerpt(unknown[0], 30)} is not one the page offers"
    other = got.get("other_reason", "")
    if not isinstance(other, str) or len(other) > OTHER_REASON_MAX:
        return {}, f"page {page}: other_reason must be a text of at most {OTHER_REASON_MAX} characters"
    return {"strength": strength_of(level), "reasons": json.dumps(list(dict.fromkeys(reasons)), separators=(",", ":")),
            "other_reason": other}, ""


def _page_records(key: dict, page: str, got, design: str, shown=None) -> tuple[list[dict], str]:
    """Ratings of one page (stimulus, rating, choice, strength, reasons, other_reason), or a problem. shown: the
    page's stimuli in the order this session showed them (left first), to check a five-level answer's side."""
    spec = key["pages"][page]
    if not isinstance(got, dict):
        return [], f"page {page} answer is not an object"
    if design == "parallel":
        out = []
        for sid in spec["stimuli"]:
            v = got.get(sid)
            try:
                x = float(v)
            except (TypeError, ValueError):
                return [], f"page {page}: no rating for a stimulus" if v is None else \
                    f"page {page}: rating {excerpt(str(v), 20)} is not a number"
            if not (np.isfinite(x) and 0 <= x <= 100):
                return [], f"page {page}: rating {x:g} is outside 0-100"
            out.append({"stimulus": sid, "rating": x, "choice": "", "strength": "", "reasons": "[]",
                        "other_reason": ""})
        unknown = set(got) - set(spec["stimuli"])
        if unknown:
            return [], f"page {page}: {len(unknown)} rated stimuli are not on the page"
        return out, ""
    c = got.get("choice")
    if c != "none" and c not in spec["stimuli"]:
        return [], f"page {page}: choice {excerpt(str(c), 20)} is neither a stimulus of the page nor 'none'"
    extra, problem = _pair_answer(key, page, got, c, shown)
    if problem:
        return [], problem
    return [{"stimulus": sid, "rating": np.nan, "choice": str(c), **extra} for sid in spec["stimuli"]], ""


def score_checks(key: dict, page: str, recs: list[dict]) -> list[dict]:
    """Each attention check of a page: expected, answered, passed."""
    out = []
    spec = key["pages"][page]
    by = {r["stimulus"]: r for r in recs}
    for c in spec["checks"]:
        if key["design"] == "parallel":
            got = by[c["stimulus"]]["rating"]
            if c["kind"] == "given":
                ok = abs(got - c["expected"]) <= c["tolerance"]
                expected = f"{c['expected']} +- {c['tolerance']}"
                answered = f"{got:g}"
            else:
                ref = by[c["reference"]]["rating"]
                ok = got < ref
                expected, answered = "below the matched reference", f"{got:g} vs {ref:g}"
        else:
            choice = recs[0]["choice"] if recs else ""
            equal = "they are equal" if key.get("answers") == "five" else "no preference"
            if c["kind"] == "given":
                ok, expected = choice == c["expected"], equal
            else:
                ok, expected = choice != c["stimulus"], "not the mismatched stimulus"
            answered = equal if choice == "none" else ("mismatched" if choice == c["stimulus"] else
                                                       "the other stimulus")
        out.append({"page": page, "check": c["kind"], "stimulus": c["stimulus"], "expected": expected,
                    "answered": answered, "passed": bool(ok)})
    return out


def import_study(results, key: dict, params) -> tuple[pd.DataFrame, pd.DataFrame, pd.DataFrame, str, dict]:
    """-> (ratings, checks, workers, report markdown, counts)."""
    from annotation.workers import filter_assignments, filter_report

    batch = read_batch(results)
    t = batch.table
    if not len(t):
        raise InputError(results, "the results file has a header but no assignments")
    col = f"Answer.{ANSWER_FIELD}"
    if col not in t.columns:
        raise InputError(results, f"no {col} column: not the results of a `tgt study export` HIT (answer "
                         f"columns: {', '.join(excerpt(c, 30) for c in batch.answer_columns[:5]) or 'none'})")
    a = assignments(batch)
    sessions = {s["session"]: s for s in key["sessions"]}
    design = key["design"]
    notes = []
    if batch.truncated:
        notes.append(f"the file looks cut in the middle of its last row (line {batch.truncated}): kept as read")
    sess_col = t["Input.session_id"].astype(str).str.strip() if "Input.session_id" in t.columns else None
    # a dict per rating, made into a frame every few thousand ratings (its memory is the frame's, not the dicts')
    rows = FrameBuilder([c for c in RATING_COLUMNS if c not in ("filtered", "filter_reason")])
    checks, per = FrameBuilder(list(CHECK_COLUMNS)), FrameBuilder()
    for i, r in enumerate(a.itertuples(index=False)):
        text = str(t[col].iloc[i])
        session = sess_col.iloc[i] if sess_col is not None else ""
        if not session:
            try:
                session = str(json.loads(text).get("session", ""))
            except (ValueError, AttributeError, RecursionError):  # the answer's own problem, named below
                session = ""
        problem, recs_all, score, n_checks = "", [], np.nan, 0
        if session not in sessions:
            problem = f"unknown session {excerpt(session, 30)}"
        else:
            pages, problem = _parse(text, key, session)
            if not problem:
                wanted = [p["page"] for p in sessions[session]["pages"]]
                absent = [p for p in wanted if p not in pages]
                if absent:
                    problem = f"{len(absent)} of {len(wanted)} pages unanswered"
            if not problem:
                passed = []
                shown = {p["page"]: p["stimuli"] for p in sessions[session]["pages"]}
                for pg in wanted:
                    recs, problem = _page_records(key, pg, pages[pg], design, shown.get(pg))
                    if problem:
                        break
                    for c in score_checks(key, pg, recs):
                        checks.append({"assignment": r.assignment, "worker": r.worker, **c})
                        passed.append(c["passed"])
                    spec = key["pages"][pg]
                    for rec in recs:
                        st = key["stimuli"][rec["stimulus"]]
                        recs_all.append({"page": pg, "page_kind": spec["kind"], "item": spec["item"],
                                         "system": st["system"], "kind": st["kind"], **rec})
                if problem:
                    recs_all = []
                elif passed:
                    score, n_checks = float(np.mean(passed)), len(passed)
        watch = float(sessions[session].get("watch_seconds", np.nan)) if session in sessions else np.nan
        per.append({"row": r.row, "assignment": r.assignment, "hit": r.hit, "worker": r.worker, "status": r.status,
                    "work_time_s": r.work_time_s, "approval_rate": r.approval_rate, "approved": r.approved,
                    "approval_total": r.approval_total, "duration": watch, "attention_score": score,
                    "answer_problem": problem, "clip": session, "checks": n_checks})
        base = {"assignment": r.assignment, "hit": r.hit, "worker": r.worker, "session": session}
        rows.extend({**base, **rec} for rec in recs_all)
    del batch, t, a, sess_col  # the answers' text (most of the file) is not needed past here: free it now
    per_a = per.frame()
    verdict, workers = filter_assignments(per_a, params)
    ratings = rows.frame()
    # each rating gets its assignment's verdict (a left join; looked up, so the ratings are not copied)
    v = verdict.drop_duplicates("assignment").set_index("assignment")
    ratings["filtered"] = ratings["assignment"].map(v["filtered"]).fillna(True).astype(bool)
    ratings["filter_reason"] = ratings["assignment"].map(v["filter_reason"]).fillna("")
    ratings = ratings.astype({"rating": float})
    checks_df = checks.frame()
    report = filter_report(verdict, workers, params, str(results), notes)
    report += check_report(checks_df)
    kept = ~verdict["filtered"]
    counts = {"assignments": int(len(verdict)), "workers": int(len(workers)),
              "filtered_assignments": int(verdict["filtered"].sum()),
              "filtered_workers": int(workers["filtered"].sum()), "kept_assignments": int(kept.sum()),
              "ratings": int(len(ratings)), "kept_ratings": int((~ratings["filtered"]).sum()),
              "checks": int(len(checks_df)), "checks_failed": int((~checks_df["passed"]).sum()) if len(checks_df) else 0}
    return ratings, checks_df, workers, report, counts


def check_report(checks: pd.DataFrame) -> str:
    """The attention checks: passed per kind, and every failed one (filter_report, above it, lists every excluded
    worker and assignment with its reason)."""
    e = md_escape
    lines = ["## Attention checks", ""]
    if not len(checks):
        lines += ["No attention check was answered.", ""]
    else:
        for kind, g in checks.groupby("check", sort=True):
            lines.append(f"- {kind}: {int(g['passed'].sum())} of {len(g)} passed")
        failed = checks[~checks["passed"]]
        lines += ["", f"### Failed checks ({len(failed)})", ""]
        if len(failed):
            lines += ["| worker | assignment | check | expected | answered |", "|---|---|---|---|---|"]
            lines += [f"| {e(r.worker)} | {e(r.assignment)} | {e(r.check)} | {e(r.expected)} | {e(r.answered)} |"
                      for r in failed.itertuples(index=False)]
        lines.append("")
    return "\n".join(lines)
