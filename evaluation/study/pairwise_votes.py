"""The five-level pairwise answer of the GENEA leaderboard (2025) and its reasons ("JUICE"), and the leaderboard's
vote table made from our imported ratings (docs/study.md, "Pairwise answers").

A five-level page asks which of two clips is better: Left clearly better, Left slightly better, They are equal,
Right slightly better, Right clearly better (the leaderboard's vote values LeftClearlyBetter, LeftSlightlyBetter,
TheyAreEqual, RightSlightlyBetter, RightClearlyBetter), and, unless the two are equal, why: one or more reasons of
the question's list (the leaderboard's JUICE options) and a free text when "Other" is chosen. The three-level page
(Left is better / No preference / Right is better) stays available as `answers=three`; a key written before the
five-level answer existed has no `answers` and reads as three.

What this relies on: the vote values, the reason values and their wording are those of the leaderboard's study
front-end (its `config/constants` JUICE_MOTION, JUICE_SPEECH and DEFAULT_OPTION, and its JUICE board's labels, as the
`search` tool returned them); the vote table's columns and their meaning (winner model_a | model_b | tie, strong
for "clearly", is_strong False for a tie in the mismatch study, juiceOptions a JSON list) are those of
genea-workshop/leaderboard-statistical-analysis (helpers.py `who_won_and_is_it_strong_pref`,
`convert_to_battle_csv`; README.md; battles_mismatch.csv).
"""

from __future__ import annotations

import json

import pandas as pd

from tgt_dataset.errors import TgtError

ANSWERS = ("five", "three")
EQUAL = "TheyAreEqual"
LEVELS = ("LeftClearlyBetter", "LeftSlightlyBetter", EQUAL, "RightSlightlyBetter", "RightClearlyBetter")
LEVEL_LABELS = {"LeftClearlyBetter": "Left clearly better", "LeftSlightlyBetter": "Left slightly better",
                EQUAL: "They are equal", "RightSlightlyBetter": "Right slightly better",
                "RightClearlyBetter": "Right clearly better"}
# question -> [(value, label)], the "other" option last (its text travels as other_reason)
REASONS = {
    "human_likeness": [
        ("UnrealisticMotion", "Unrealistic motion (glitches/artefacts, limbs/body penetrating each other, "
                              "physically impossible motion)"),
        ("MotionSmoothness", "The smoothness of the motion"),
        ("AmountIntensityOfMotion", "The amount and intensity of motion"),
        ("RecognisableGestures", "Recognisable gestures"),
        ("MotionOther", "Other (please specify factors not listed above):"),
    ],
    "appropriateness": [
        ("FitRhythmTiming", "Fit the rhythm and timing of the speech better"),
        ("EmphasizeCorrectParts", "Emphasised the correct part (or parts) of the speech"),
        ("BetterMatchContentMeaning", "Better matched the content and meaning of the speech"),
        ("BetterFitForEmotion", "Better fit for the emotion of the speech"),
        ("SpeechOther", "Other (please specify factors not listed above):"),
    ],
}
OTHER_REASON_MAX = 2000
VOTE_COLUMNS = ["user", "input_code", "model_a", "model_b", "winner", "is_strong", "juiceOptions",
                "juiceOtherReason"]


def resolve_answers(design: str, question: str, answers: str | None, reasons: bool | None) -> dict:
    """The key's answer settings: {"answers": five|three, "reasons": [{"value", "label"}], "other_reason": value}
    for design=pairwise (answers=None: five; reasons=None: the question's list when it has one), {} for parallel."""
    if design != "pairwise":
        if answers not in (None, ""):
            raise TgtError(f"study export: answers={answers} is for design=pairwise (parallel pages have sliders)")
        if reasons:
            raise TgtError("study export: reasons= is for design=pairwise with answers=five")
        return {}
    answers = answers or "five"
    if answers not in ANSWERS:
        raise TgtError(f"study export: answers must be one of {', '.join(ANSWERS)}, got {answers!r}")
    listed = REASONS.get(question, [])
    if answers == "three":
        if reasons:
            raise TgtError("study export: reasons=true needs answers=five (the three-level page asks no reasons)")
        listed = []
    elif reasons is False:
        listed = []
    elif reasons and not listed:
        raise TgtError(f"study export: question={question} has no list of reasons (the leaderboard's are for "
                       f"{', '.join(REASONS)}); reasons=false turns them off")
    return {"answers": answers, "reasons": [{"value": v, "label": lab} for v, lab in listed],
            "other_reason": listed[-1][0] if listed else ""}


def key_answers(key: dict) -> str:
    """five | three (pairwise), "" (parallel); a key written before the five-level answer reads as three."""
    if key.get("design") != "pairwise":
        return ""
    return key.get("answers") or "three"


def key_reasons(key: dict) -> list[str]:
    return [r["value"] for r in key.get("reasons") or []]


def strength_of(level: str) -> str:
    """strong | weak | "" (equal)."""
    return "" if level == EQUAL else ("strong" if "Clearly" in level else "weak")


def votes_from_ratings(ratings: pd.DataFrame, key: dict, mismatched: bool = False) -> pd.DataFrame:
    """The leaderboard's vote table from `tgt study import`'s ratings of a pairwise study: one row per answered,
    kept page of two systems (check pages and filtered assignments left out), model_a the system shown on the
    left in that session, winner model_a | model_b | tie, is_strong (False for ties and for the three-level
    answer, whose wins count as weak), juiceOptions a JSON list, juiceOtherReason the free text.

    mismatched=True adds the mismatched-speech check pages as the leaderboard's mismatch study names them: the
    reference system against "<system>_Mismatched" (its motion of another item under this item's speech)."""
    if key.get("design") != "pairwise":
        raise TgtError(f"votes_from_ratings: a pairwise study's ratings are needed, not design={key.get('design')}")
    missing = [c for c in ("assignment", "worker", "session", "page", "page_kind", "item", "stimulus", "choice",
                           "filtered") if c not in ratings.columns]
    if missing:
        raise TgtError(f"votes_from_ratings: the ratings lack the columns {missing} (made by `tgt study import`?)")
    pages = key["pages"]
    kinds = {"pair"} | ({"check"} if mismatched else set())
    use = ratings[ratings["page_kind"].isin(kinds) & ~ratings["filtered"].astype(bool)]
    if mismatched:
        mis_pages = {p for p, spec in pages.items() if spec["kind"] == "check"
                     and any(c["kind"] == "mismatch" for c in spec["checks"])}
        use = use[(use["page_kind"] == "pair") | use["page"].isin(mis_pages)]
    shown = {(s["session"], p["page"]): p["stimuli"] for s in key["sessions"] for p in s["pages"]}
    stimuli = key["stimuli"]
    rows = []
    for (assignment, page), g in use.groupby(["assignment", "page"], sort=False):
        first = g.iloc[0]
        order = shown.get((first["session"], page))
        if order is None or len(order) != 2 or set(order) != set(g["stimulus"]):
            raise TgtError(f"votes_from_ratings: page {page} of assignment {assignment} is not a two-stimulus page "
                           f"of session {first['session']} in the key")
        left, right = order
        choice = str(first["choice"])
        if choice not in (left, right, "none"):
            raise TgtError(f"votes_from_ratings: page {page} of assignment {assignment}: choice {choice!r} is "
                           "neither of its stimuli nor 'none'")
        winner = "tie" if choice == "none" else ("model_a" if choice == left else "model_b")
        strength = str(first["strength"]) if "strength" in g.columns and pd.notna(first["strength"]) else ""
        reasons = first["reasons"] if "reasons" in g.columns and isinstance(first["reasons"], str) else "[]"
        other = first["other_reason"] if "other_reason" in g.columns and isinstance(first["other_reason"], str) \
            else ""
        name = {s: stimuli[s]["system"] + ("_Mismatched" if stimuli[s]["kind"] == "mismatch" else "")
                for s in (left, right)}
        rows.append({"user": str(first["worker"]), "input_code": str(first["item"]),
                     "model_a": name[left], "model_b": name[right], "winner": winner,
                     "is_strong": bool(winner != "tie" and strength == "strong"),
                     "juiceOptions": json.dumps(json.loads(reasons or "[]"), separators=(",", ":")),
                     "juiceOtherReason": other})
    out = pd.DataFrame(rows, columns=VOTE_COLUMNS)
    return out.astype({"is_strong": bool})
