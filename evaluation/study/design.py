"""A study's design: blinded stimuli, pages, attention checks and the per-session orders (docs/study.md).

parallel (HEMVIP-like): one page per speech item with every system's stimulus of that item, each rated on a
0-100 slider. pairwise: one page per item and pair of systems, an A/B choice: five levels (left clearly /
slightly better, equal, right slightly / clearly better) with the reasons, as the GENEA leaderboard, or
(answers=three) left / no preference / right.

Attention checks, as the field uses them:
- mismatch: a stimulus whose motion belongs to another item (the reference system's motion of that item under
  this item's speech), on the page of this item; an attentive rater rates it below the reference system's
  matched stimulus on the same page (parallel) or does not prefer it to the matched one (pairwise).
- given: a page on which one stimulus (parallel) or both (pairwise) show, from the middle of the clip on, a line
  asking for a given answer (a rating within +-tolerance, or "no preference"); only a rater who watches sees it.

Stimulus and page ids are random tokens; what they stand for is only in the key (`private/key.json`).
"""

from __future__ import annotations

from dataclasses import dataclass
from itertools import combinations

import numpy as np

from tgt_dataset.errors import TgtError

DESIGNS = ("parallel", "pairwise")
QUESTIONS = {
    "human_likeness": "How human-like does the gesture motion appear?",
    "appropriateness": "How appropriate are the gestures for the speech?",
}
PAIRWISE_QUESTIONS = {
    "human_likeness": "Which video's gesture motion appears more human-like?",
    "appropriateness": "In which video are the gestures more appropriate for the speech?",
    "diversity": "Which video shows more diverse gestures?",
}


@dataclass(frozen=True)
class CheckParams:
    mismatch: int = 1  # mismatched-speech stimuli per session (parallel: one extra slider on a page)
    given: int = 1  # pages that ask for a given answer
    tolerance: int = 5  # a given rating passes within +- this
    reference: str = "ground_truth"  # whose motion the mismatched stimulus shows (absent: the first system)


def question_text(design: str, question: str, text: str = "") -> str:
    if text:
        return text
    table = QUESTIONS if design == "parallel" else PAIRWISE_QUESTIONS
    if question not in table:
        raise TgtError(f"study export: question={question!r} has no wording for design={design}; give "
                       f"question_text=... or one of {', '.join(table)}")
    return table[question]


def _tokens(rng: np.random.Generator, n: int, prefix: str) -> list[str]:
    out: set[str] = set()
    while len(out) < n:
        out.add(prefix + "".join(rng.choice(list("0123456789abcdef"), size=10)))
    return list(rng.permutation(sorted(out)))


def resolve_pairs(systems: list[str], pairs) -> list[tuple[str, str]]:
    """pairwise: every pair of systems (pairs=None), or the given ones ([[ours, robot], ...])."""
    if not pairs:
        return list(combinations(systems, 2))
    out = []
    for p in pairs:
        if not isinstance(p, (list, tuple)) or len(p) != 2 or p[0] == p[1] or any(s not in systems for s in p):
            raise TgtError(f"study export: pairs entry {p!r} must name two different systems of {systems}")
        key = tuple(sorted(p, key=systems.index))
        if key in out:
            raise TgtError(f"study export: pair {list(key)} is listed twice")
        out.append(key)
    return out


def build_design(design: str, question: str, qtext: str, items: list[dict], systems: list[str],
                 checks: CheckParams, sessions: int, seed: int, pairs=None, answers: str | None = None,
                 reasons: bool | None = None) -> dict:
    """The key: {design, question, question_text, systems, items, stimuli, pages, sessions}; pairwise also
    {answers: five | three, reasons: [{value, label}], other_reason} (pairwise_votes.resolve_answers: answers=None
    is five).

    items: [{"id", "text", "duration"}]. stimuli: id -> {item, system, kind: system|mismatch|given, source_item,
    expected, overlay}. pages: id -> {item, kind: rating|pair|check, stimuli, pair, checks}. sessions: the HIT
    rows: [{"session", "pages": [{"page", "stimuli": [ids in the order shown]}]}]."""
    if design not in DESIGNS:
        raise TgtError(f"study export: design must be one of {', '.join(DESIGNS)}, got {design!r}")
    if sessions < 1:
        raise TgtError(f"study export: sessions must be at least 1, got {sessions}")
    from .pairwise_votes import LEVEL_LABELS, EQUAL, resolve_answers

    answer_opts = resolve_answers(design, question, answers, reasons)
    equal_label = LEVEL_LABELS[EQUAL] if answer_opts.get("answers") == "five" else "No preference"
    rng = np.random.default_rng(seed)
    pair_list = resolve_pairs(systems, pairs) if design == "pairwise" else []
    k = len(items)
    if k < 1:
        raise TgtError("study export: no speech items to study")
    if checks.mismatch and k < 2:
        raise TgtError("study export: a mismatched-speech check needs at least two items (attention.mismatch=0 "
                       "turns it off)")
    n_mis = min(checks.mismatch, k) if checks.mismatch > 0 else 0
    n_given = max(0, checks.given)
    ref = checks.reference if checks.reference in systems else systems[0]
    n_stim = k * len(systems) + n_mis + n_given * (1 if design == "parallel" else 2)
    stim_ids = iter(_tokens(rng, n_stim, "s"))
    stimuli: dict[str, dict] = {}
    of: dict[tuple[int, str], str] = {}
    for i, it in enumerate(items):
        for s in systems:
            sid = next(stim_ids)
            stimuli[sid] = {"item": it["id"], "system": s, "kind": "system", "source_item": it["id"],
                            "expected": None, "overlay": ""}
            of[(i, s)] = sid
    pages_spec: list[dict] = []
    if design == "parallel":
        for i, it in enumerate(items):
            pages_spec.append({"item": it["id"], "kind": "rating", "stimuli": [of[(i, s)] for s in systems],
                               "pair": None, "checks": []})
    else:
        for i, it in enumerate(items):
            for a, b in pair_list:
                pages_spec.append({"item": it["id"], "kind": "pair", "stimuli": [of[(i, a)], of[(i, b)]],
                                   "pair": [a, b], "checks": []})
    # mismatched speech: another item's motion under this item's speech
    mis_items = sorted(int(x) for x in rng.choice(k, size=n_mis, replace=False)) if n_mis else []
    for i in mis_items:
        j = int((i + 1 + rng.integers(k - 1)) % k)
        sid = next(stim_ids)
        stimuli[sid] = {"item": items[i]["id"], "system": ref, "kind": "mismatch", "source_item": items[j]["id"],
                        "expected": None, "overlay": ""}
        check = {"kind": "mismatch", "stimulus": sid, "reference": of[(i, ref)]}
        if design == "parallel":
            page = next(p for p in pages_spec if p["item"] == items[i]["id"])
            page["stimuli"].append(sid)
            page["checks"].append(check)
        else:
            pages_spec.append({"item": items[i]["id"], "kind": "check", "stimuli": [of[(i, ref)], sid],
                               "pair": None, "checks": [check]})
    # pages asking for a given answer
    for _ in range(n_given):
        i = int(rng.integers(k))
        if design == "parallel":
            expected = int(rng.choice(np.r_[10:40, 61:91]))
            sid = next(stim_ids)
            replaced = systems[int(rng.integers(len(systems)))]
            stimuli[sid] = {"item": items[i]["id"], "system": replaced, "kind": "given",
                            "source_item": items[i]["id"], "expected": expected,
                            "overlay": f"Attention check: set this slider to {expected}"}
            ids = [sid if s == replaced else of[(i, s)] for s in systems]
            pages_spec.append({"item": items[i]["id"], "kind": "check", "stimuli": ids, "pair": None,
                               "checks": [{"kind": "given", "stimulus": sid, "expected": expected,
                                           "tolerance": int(checks.tolerance)}]})
        else:
            a, b = (systems[int(x)] for x in rng.choice(len(systems), size=2, replace=False))
            ids = []
            for s in (a, b):
                sid = next(stim_ids)
                stimuli[sid] = {"item": items[i]["id"], "system": s, "kind": "given", "source_item": items[i]["id"],
                                "expected": "none", "overlay": f"Attention check: choose '{equal_label}'"}
                ids.append(sid)
            pages_spec.append({"item": items[i]["id"], "kind": "check", "stimuli": ids, "pair": None,
                               "checks": [{"kind": "given", "stimulus": ids[0], "expected": "none"}]})
    page_ids = _tokens(rng, len(pages_spec), "p")
    pages = dict(zip(page_ids, pages_spec))
    session_ids = [f"session{n:03d}" for n in range(sessions)]
    rows = []
    real = [p for p in page_ids if pages[p]["kind"] != "check"]
    check_pages = [p for p in page_ids if pages[p]["kind"] == "check"]
    for sess in session_ids:
        order = [real[int(x)] for x in rng.permutation(len(real))]
        for p in check_pages:  # never the first page: the rater has seen what a page is first
            order.insert(int(rng.integers(1, len(order) + 1)), p)
        rows.append({"session": sess, "pages": [{"page": p, "stimuli": [pages[p]["stimuli"][int(x)] for x in
                                                                        rng.permutation(len(pages[p]["stimuli"]))]}
                                                for p in order]})
    return {"design": design, "question": question, "question_text": qtext, "systems": list(systems),
            "items": items, "stimuli": stimuli, "pages": pages, "sessions": rows, **answer_opts}


def session_duration(key: dict, session: dict) -> float:
    """Seconds a session takes to watch (each page's speech once): the floor of a plausible work time."""
    dur = {it["id"]: float(it["duration"]) for it in key["items"]}
    return float(sum(dur[key["pages"][p["page"]]["item"]] for p in session["pages"]))
