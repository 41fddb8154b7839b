"""The five-level pairwise page in headless Chromium (as tests/study/test_study_browser.py): a page needs a level,
and unless "They are equal" at least one reason ("Other" needs its text); equal greys the reasons out; what it
posts is what `tgt study import` reads and votes_from_ratings turns into the leaderboard's votes."""

from __future__ import annotations

import json
import shutil
import tempfile
from pathlib import Path

import pytest

from annotation.workers import FilterParams
from evaluation.study.design import CheckParams, build_design
from evaluation.study.export import session_pages
from evaluation.study.page import page_options, render_page, safe_json
from evaluation.study.pairwise_votes import votes_from_ratings
from evaluation.study.results import import_study

from tests.annotation.test_hit_browser import _driver, _Server, _wait_for
from tests.study.test_study_browser import _results_csv

pytestmark = pytest.mark.browser

ITEMS = [{"id": f"item{k}", "text": "we built a wall", "duration": 2.0} for k in range(2)]


@pytest.fixture(scope="module")
def five():
    tmp = Path(tempfile.mkdtemp(prefix="tgt-study5-"))
    key = build_design("pairwise", "human_likeness", "Which video's gesture motion appears more human-like?", ITEMS,
                       ["ground_truth", "ours"], CheckParams(mismatch=1, given=1), sessions=1, seed=3)
    sess = key["sessions"][0]
    values = {"session_id": sess["session"], "pages": safe_json(session_pages(key, sess, ""))}
    (tmp / "five.html").write_text(render_page("pairwise", key["question_text"], values, options=page_options(key)))
    server = _Server(tmp)
    driver = _driver(tmp)
    yield driver, server, key, sess
    driver.quit()
    server.close()
    shutil.rmtree(tmp, ignore_errors=True)


def test_five_levels_and_reasons_post_what_import_reads(five, tmp_path):
    import urllib.parse

    driver, server, key, sess = five
    driver.get(f"{server.url}/five.html?assignmentId=A5&hitId=H1&workerId=W1"
               f"&turkSubmitTo={urllib.parse.quote(server.url)}")
    _wait_for(driver, "progress")
    find = lambda i: driver.find_element("id", i)  # noqa: E731
    find("next-btn").click()
    assert "Choose how the left and right videos compare" in find("messages").text
    assert not find("reason-MotionSmoothness").is_enabled()  # nothing chosen yet: reasons greyed out
    # (level, reasons, other text) per page, in the session's order
    plan = [("LeftClearlyBetter", ["MotionSmoothness", "RecognisableGestures"], ""),
            ("TheyAreEqual", [], ""),
            ("RightSlightlyBetter", ["MotionOther"], "the hands float"),
            ("RightClearlyBetter", ["UnrealisticMotion"], ""),
            ("LeftSlightlyBetter", ["AmountIntensityOfMotion"], "")]
    pages = sess["pages"]
    expected = {}
    for i, page in enumerate(pages):
        level, reasons, other = plan[i % len(plan)]
        find(f"level-{level}").click()
        if level == "TheyAreEqual":
            assert not find("reason-UnrealisticMotion").is_enabled() and not find("other-reason").is_enabled()
        else:
            if i < len(pages) - 1:  # a decided answer without a reason is refused
                find("next-btn").click()
                assert "Choose at least one reason" in find("messages").text
                assert find("progress").text == f"Page {i + 1} of {len(pages)}"
            for r in reasons:
                find(f"reason-{r}").click()
            if other:
                if i < len(pages) - 1:
                    find("next-btn").click()  # "Other" without its text is refused
                    assert "describe 'Other'" in find("messages").text
                find("other-reason").send_keys(other)
        left, right = page["stimuli"]
        expected[page["page"]] = (level, "none" if level == "TheyAreEqual" else
                                  (left if level.startswith("Left") else right), reasons, other)
        if i < len(pages) - 1:
            find("next-btn").click()
            assert find("progress").text == f"Page {i + 2} of {len(pages)}"
            assert not find("level-TheyAreEqual").is_selected()  # a new page starts unanswered
    driver.execute_script("window.tgtStudy.go(0)")  # back to page 1: its answer is kept
    assert find(f"level-{plan[0][0]}").is_selected() and find("reason-MotionSmoothness").is_selected()
    driver.execute_script(f"window.tgtStudy.go({len(pages) - 1})")
    find("submit-btn").click()
    _wait_for(driver, "done")
    posted = server.posts[0][1]["ratings"][0]
    answer = json.loads(posted)
    for page, (level, choice, reasons, other) in expected.items():
        a = answer["pages"][page]
        assert (a["level"], a["choice"], a["reasons"], a["other_reason"]) == (level, choice, reasons, other)
    f = tmp_path / "results.csv"
    _results_csv(f, sess, posted)
    ratings, checks, _, report, _ = import_study(f, key, FilterParams(min_approved=0, min_approval_rate=0,
                                                                       min_work_time_s=0, attention_min_agreement=0))
    assert "answer (" not in report
    got = ratings.groupby("page").first()
    for page, (level, choice, reasons, other) in expected.items():
        assert got.loc[page, "choice"] == choice and json.loads(got.loc[page, "reasons"]) == reasons
        assert got.loc[page, "strength"] == ("" if choice == "none" else "strong" if "Clearly" in level else "weak")
    votes = votes_from_ratings(ratings, key)
    pair_pages = [p["page"] for p in pages if key["pages"][p["page"]]["kind"] == "pair"]
    assert len(votes) == len(pair_pages)
    by_item = {(v.input_code, v.model_a): v for v in votes.itertuples(index=False)}
    for p in pages:
        if key["pages"][p["page"]]["kind"] != "pair":
            continue
        level, _, reasons, other = expected[p["page"]]
        v = by_item[(key["pages"][p["page"]]["item"], key["stimuli"][p["stimuli"][0]]["system"])]
        assert v.winner == ("tie" if level == "TheyAreEqual" else "model_a" if level.startswith("Left") else "model_b")
        assert v.is_strong == ("Clearly" in level) and json.loads(v.juiceOptions) == reasons
        assert v.juiceOtherReason == other
