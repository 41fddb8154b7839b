"""The GENEA leaderboard's five-level pairwise answer with its reasons: `tgt study export design=pairwise` writes it,
`tgt study simulate` answers it, `tgt study import` keeps the level and the reasons, and votes_from_ratings makes
the leaderboard's vote table; the three-level answer and old keys still work (docs/study.md, "Pairwise answers")."""

from __future__ import annotations

import csv
import io
import json
from pathlib import Path

import pandas as pd
import pytest

from annotation.workers import FilterParams
from evaluation.study.design import CheckParams, build_design, question_text
from evaluation.study.export import input_csv
from evaluation.study.pairwise_votes import LEVELS, REASONS, VOTE_COLUMNS, votes_from_ratings
from evaluation.study.results import import_study
from evaluation.study.simulate import RaterParams, simulate_results
from tgt_dataset.cli import main, run
from tgt_dataset.errors import TgtError

from .conftest import export_args


from tests.conftest import REALDATA

SAMPLE = REALDATA / "genea" / "battles_mismatch.csv"
ITEMS = [{"id": f"talk{i}_0", "text": "we built a big wall", "duration": 4.0} for i in range(5)]
SYSTEMS = ["ground_truth", "ours", "robot"]
TRUTH = {"ground_truth": 75, "ours": 60, "robot": 35}
NO_FILTERS = FilterParams(min_approved=0, min_approval_rate=0, min_work_time_s=0, attention_min_agreement=0)


def _simulated(key: dict, tmp: Path, raters: int = 40, seed: int = 1, **params) -> Path:
    rows = list(csv.DictReader(io.StringIO(input_csv(key, "https://example.org/s/"))))
    text, _ = simulate_results(key, rows, TRUTH, raters, RaterParams(**params), seed)
    f = tmp / "results.csv"
    f.write_text(text, encoding="utf-8")
    return f


def _posted(results: Path) -> dict:
    """(worker, page) -> the page's answer as the simulated rater posted it."""
    out = {}
    for r in csv.DictReader(open(results, encoding="utf-8")):
        for page, a in json.loads(r["Answer.ratings"])["pages"].items():
            out[(r["WorkerId"], page)] = a
    return out


def test_five_level_study_end_to_end(study_inputs, tmp_path):
    """export (videos at 48 px) -> simulate -> import -> votes: the page asks five levels and the reasons, the key
    records them, the ratings keep level and reasons, and every vote row says what its rater posted."""
    out = tmp_path / "pw5"
    run(export_args(study_inputs, out, design="pairwise", extra=["question=appropriateness"], segments=2))
    key = json.loads((out / "private" / "key.json").read_text())
    assert key["answers"] == "five" and key["other_reason"] == "SpeechOther"
    assert [r["value"] for r in key["reasons"]] == [v for v, _ in REASONS["appropriateness"]]
    page = (out / "hit.html").read_text()
    for level in LEVELS:
        assert f'id="level-{level}" value="{level}"' in page
    assert "Left clearly better" in page and "They are equal" in page and "Right slightly better" in page
    for value, label in REASONS["appropriateness"]:
        assert f'id="reason-{value}"' in page and label in page
    assert 'id="other-reason"' in page and 'id="choice-left"' not in page
    given = [s for s in key["stimuli"].values() if s["kind"] == "given"]
    assert given and all(s["overlay"] == "Attention check: choose 'They are equal'" for s in given)

    run(["study", "simulate", f"study={out}", "truth={ground_truth: 80, lively: 55, calm: 30}", "raters=24",
         "inattentive=0", "low_approval=0"])
    run(["study", "import", f"study={out}"])
    ratings = pd.read_parquet(out / "imported" / "ratings.parquet")
    checks = pd.read_parquet(out / "imported" / "checks.parquet")
    assert set(checks["check"]) == {"given", "mismatch"}
    assert checks.loc[checks["check"] == "given", "passed"].all()  # attentive raters choose "They are equal"
    assert checks.loc[checks["check"] == "mismatch", "passed"].mean() > 0.8
    pair = ratings[ratings["page_kind"] == "pair"]
    assert set(pair["strength"]) <= {"strong", "weak", ""} and {"strong", "weak"} <= set(pair["strength"])
    assert ((pair["strength"] == "") == (pair["choice"] == "none")).all()
    allowed = {v for v, _ in REASONS["appropriateness"]}
    assert all(set(json.loads(r)) <= allowed for r in pair["reasons"])

    votes = votes_from_ratings(ratings, key)
    assert list(votes.columns) == VOTE_COLUMNS and votes["is_strong"].dtype == bool
    kept = ratings[~ratings["filtered"]]
    assert len(votes) == kept[kept["page_kind"] == "pair"].groupby(["assignment", "page"]).ngroups > 0
    posted = _posted(out / "results.csv")
    shown = {(s["session"], p["page"]): p["stimuli"] for s in key["sessions"] for p in s["pages"]}
    firsts = kept[kept["page_kind"] == "pair"].drop_duplicates(["assignment", "page"])
    for v, r in zip(votes.itertuples(index=False), firsts.itertuples(index=False)):
        a = posted[(r.worker, r.page)]
        left, right = shown[(r.session, r.page)]
        assert (v.user, v.input_code) == (r.worker, r.item)
        assert (v.model_a, v.model_b) == (key["stimuli"][left]["system"], key["stimuli"][right]["system"])
        want = {"LeftClearlyBetter": ("model_a", True), "LeftSlightlyBetter": ("model_a", False),
                "TheyAreEqual": ("tie", False), "RightSlightlyBetter": ("model_b", False),
                "RightClearlyBetter": ("model_b", True)}[a["level"]]
        assert (v.winner, v.is_strong) == want
        assert json.loads(v.juiceOptions) == a["reasons"] and v.juiceOtherReason == a["other_reason"]
        assert (v.winner == "tie") == (json.loads(v.juiceOptions) == [])
    # the mismatched-speech checks as the leaderboard's mismatch study: ground_truth against ground_truth_Mismatched
    mis = votes_from_ratings(ratings, key, mismatched=True)
    extra = mis["model_a"].str.endswith("_Mismatched") | mis["model_b"].str.endswith("_Mismatched")
    mis_pages = [p for p, spec in key["pages"].items() if any(c["kind"] == "mismatch" for c in spec["checks"])]
    assert extra.sum() == kept[kept["page"].isin(mis_pages)].groupby(["assignment", "page"]).ngroups > 0
    assert all({a, b} == {"ground_truth", "ground_truth_Mismatched"}
               for a, b in zip(mis.loc[extra, "model_a"], mis.loc[extra, "model_b"]))
    pd.testing.assert_frame_equal(mis[~extra].reset_index(drop=True), votes)


def test_simulated_strength_follows_the_truth(tmp_path):
    """The bigger the true difference, the more of the better system's wins are "clearly" (75 vs 35 against 75
    vs 60), and the better system wins most decided votes; reasons come from the question's list."""
    key = build_design("pairwise", "human_likeness", question_text("pairwise", "human_likeness"), ITEMS, SYSTEMS,
                       CheckParams(), sessions=4, seed=2)
    ratings, _, _, _, _ = import_study(_simulated(key, tmp_path, raters=60, inattentive=0), key, NO_FILTERS)
    votes = votes_from_ratings(ratings, key)

    def wins(a, b):
        v = votes[((votes.model_a == a) & (votes.model_b == b)) | ((votes.model_a == b) & (votes.model_b == a))]
        won = v[((v.model_a == a) & (v.winner == "model_a")) | ((v.model_b == a) & (v.winner == "model_b"))]
        lost = v[((v.model_a == b) & (v.winner == "model_a")) | ((v.model_b == b) & (v.winner == "model_b"))]
        return won, lost, v

    far_won, far_lost, _ = wins("ground_truth", "robot")
    near_won, near_lost, near = wins("ground_truth", "ours")
    assert len(far_won) > 5 * max(1, len(far_lost)) and len(near_won) > 2 * len(near_lost)
    assert far_won["is_strong"].mean() > near_won["is_strong"].mean() + 0.1
    assert (near["winner"] == "tie").any()
    listed = {v for v, _ in REASONS["human_likeness"]}
    decided = votes[votes.winner != "tie"]
    assert all(json.loads(j) and set(json.loads(j)) <= listed for j in decided["juiceOptions"])
    other = decided[decided["juiceOptions"].str.contains("MotionOther")]
    assert len(other) and (other["juiceOtherReason"] != "").all()
    assert (votes.loc[~votes["juiceOptions"].str.contains("MotionOther"), "juiceOtherReason"] == "").all()


def test_three_level_answer_and_old_keys_still_import(tmp_path):
    """answers=three keeps the old page (no level, no reasons); a key written before `answers` existed reads as
    three-level; their wins become weak votes with no reasons."""
    from evaluation.study.page import page_options, render_page

    key = build_design("pairwise", "human_likeness", "q", ITEMS, SYSTEMS, CheckParams(), sessions=3, seed=4,
                       answers="three")
    assert key["answers"] == "three" and key["reasons"] == []
    page = render_page("pairwise", "q", options=page_options(key))
    assert 'id="choice-left"' in page and 'id="level-LeftClearlyBetter"' not in page and 'id="reasons"' not in page
    assert any(s["overlay"] == "Attention check: choose 'No preference'" for s in key["stimuli"].values())
    old = {k: v for k, v in key.items() if k not in ("answers", "reasons", "other_reason")}  # an old key
    results = _simulated(old, tmp_path, raters=12)
    for k in (key, old):
        ratings, checks, _, report, counts = import_study(results, k, NO_FILTERS)
        assert counts["assignments"] == 12 and "answer (" not in report
        assert (ratings["strength"] == "").all() and (ratings["reasons"] == "[]").all()
        votes = votes_from_ratings(ratings, k)
        assert len(votes) == 12 * 5 * 3 and not votes["is_strong"].any()
        assert set(votes["winner"]) == {"model_a", "model_b", "tie"}
        assert (votes["juiceOptions"] == "[]").all()


def test_import_refuses_inconsistent_five_level_answers(tmp_path):
    key = build_design("pairwise", "appropriateness", "q", ITEMS, SYSTEMS, CheckParams(), sessions=2, seed=6)
    results = _simulated(key, tmp_path, raters=4, inattentive=0)
    rows = list(csv.DictReader(open(results, encoding="utf-8")))
    header = list(rows[0].keys())
    sess = {s["session"]: s for s in key["sessions"]}

    def edit(row, change):
        ans = json.loads(row["Answer.ratings"])
        pg = sess[row["Input.session_id"]]["pages"][0]
        change(ans["pages"][pg["page"]], pg["stimuli"])
        row["Answer.ratings"] = json.dumps(ans)

    edit(rows[0], lambda a, shown: a.update(choice=shown[1], level="LeftClearlyBetter"))  # level says left
    edit(rows[1], lambda a, shown: a.update(level="Left much better"))
    edit(rows[2], lambda a, shown: a.update(choice=shown[0], level="LeftSlightlyBetter", reasons=["MotionSmoothness"]))
    f = tmp_path / "broken.csv"
    with open(f, "w", newline="", encoding="utf-8") as fh:
        w = csv.DictWriter(fh, header)
        w.writeheader()
        w.writerows(rows)
    ratings, _, _, report, counts = import_study(f, key, NO_FILTERS)
    assert counts["filtered_assignments"] == 3
    assert "disagrees with the choice" in report and "is not one of LeftClearlyBetter" in report
    assert "'MotionSmoothness' is not one the page offers" in report  # a human-likeness reason on this page
    assert len(votes_from_ratings(ratings, key)) == 5 * 3  # only the intact assignment's pages


def test_answer_options_are_checked(study_inputs, tmp_path, capsys):
    with pytest.raises(TgtError, match="answers=five is for design=pairwise"):
        build_design("parallel", "human_likeness", "q", ITEMS, SYSTEMS, CheckParams(), 1, 0, answers="five")
    with pytest.raises(TgtError, match="answers must be one of five, three"):
        build_design("pairwise", "human_likeness", "q", ITEMS, SYSTEMS, CheckParams(), 1, 0, answers="seven")
    with pytest.raises(TgtError, match="has no list of reasons"):
        build_design("pairwise", "diversity", "q", ITEMS, SYSTEMS, CheckParams(), 1, 0, reasons=True)
    quiet = build_design("pairwise", "diversity", "q", ITEMS, SYSTEMS, CheckParams(), 1, 0)
    assert quiet["answers"] == "five" and quiet["reasons"] == []
    off = build_design("pairwise", "human_likeness", "q", ITEMS, SYSTEMS, CheckParams(), 1, 0, reasons=False)
    assert off["reasons"] == [] and off["other_reason"] == ""
    capsys.readouterr()
    with pytest.raises(SystemExit):  # refused in one line before any video is rendered
        main(export_args(study_inputs, tmp_path / "x", design="pairwise", extra=["answers=two"], segments=2))
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "answers must be one of five, three" in err
    assert not (tmp_path / "x").exists()


@pytest.mark.skipif(not SAMPLE.is_file(), reason="../shared/realdata/genea/battles_mismatch.csv is absent")
def test_votes_read_like_the_leaderboard_sample(tmp_path):
    """Our vote table has the leaderboard sample's columns, value sets and JSON list form (the sample read in place)."""
    sample = pd.read_csv(SAMPLE, dtype=str, keep_default_na=False)
    key = build_design("pairwise", "appropriateness", "q", ITEMS, SYSTEMS, CheckParams(), sessions=2, seed=8)
    ratings, _, _, _, _ = import_study(_simulated(key, tmp_path, raters=8, seed=3), key, NO_FILTERS)
    votes = votes_from_ratings(ratings, key)
    assert list(votes.columns) == list(sample.columns)
    assert set(votes["winner"]) <= set(sample["winner"]) == {"model_a", "model_b", "tie"}
    assert set(votes["is_strong"].astype(str)) <= set(sample["is_strong"]) == {"True", "False"}
    sample_reasons = {r for j in sample["juiceOptions"] for r in json.loads(j)}
    ours = {r for j in votes["juiceOptions"] for r in json.loads(j)}
    assert sample_reasons <= {v for v, _ in REASONS["appropriateness"]} and ours - {"SpeechOther"} <= sample_reasons | {
        v for v, _ in REASONS["appropriateness"]}
    assert all(j.startswith("[") and ", " not in j for j in votes["juiceOptions"])  # '["A","B"]' as the sample
    decided = votes["winner"] != "tie"
    assert decided.any() and all(json.loads(j) for j in votes.loc[decided, "juiceOptions"])  # as every sample vote
    assert all(json.loads(j) for j in sample.loc[sample["winner"] != "tie", "juiceOptions"])
    assert (sample.loc[sample["winner"] == "tie", "is_strong"] == "False").all()
    assert not votes.loc[votes["winner"] == "tie", "is_strong"].any()
