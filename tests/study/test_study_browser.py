"""The rating page in a real browser (headless Chromium + chromedriver, as tests/annotation/test_hit_browser.py):
sliders move, every slider of every page must be touched before submitting, the posted `ratings` field is what
`tgt study import` reads; the pairwise page's choices likewise; hostile cells cannot inject markup or script."""

from __future__ import annotations

import csv
import json
import shutil
import tempfile
from pathlib import Path

import pytest

from evaluation.study.design import CheckParams, build_design
from evaluation.study.export import session_pages
from evaluation.study.page import render_page, safe_json
from evaluation.study.results import import_study
from annotation.workers import FilterParams

from tests.annotation.test_hit_browser import _driver, _Server, _wait_for

pytestmark = pytest.mark.browser

ITEMS = [{"id": f"item{k}", "text": "we built a wall", "duration": 2.0} for k in range(2)]
SYSTEMS = ["ground_truth", "ours", "robot"]


def _study(design: str, tmp: Path):
    key = build_design(design, "human_likeness", "How human-like? <b>bold?</b>", ITEMS, SYSTEMS,
                       CheckParams(mismatch=1, given=1), sessions=1, seed=5,
                       answers="three" if design == "pairwise" else None)  # five levels: test_pairwise_five_browser
    sess = key["sessions"][0]
    pages = session_pages(key, sess, "")
    pages[0]["stimuli"][0]["video"] = "javascript:window.__xss=1"  # a hostile cell never becomes a src
    values = {"session_id": sess["session"], "pages": safe_json(pages)}
    (tmp / f"{design}.html").write_text(render_page(design, key["question_text"], values))
    return key, sess


@pytest.fixture(scope="module")
def browser():
    tmp = Path(tempfile.mkdtemp(prefix="tgt-study-"))
    studies = {d: _study(d, tmp) for d in ("parallel", "pairwise")}
    server = _Server(tmp)
    driver = _driver(tmp)
    yield driver, server, studies
    driver.quit()
    server.close()
    shutil.rmtree(tmp, ignore_errors=True)


def _open(driver, server, design, submit=True):
    import urllib.parse

    q = "assignmentId=TESTASSIGN&hitId=H1&workerId=W1" + (f"&turkSubmitTo={urllib.parse.quote(server.url)}" if submit else "")
    driver.get(f"{server.url}/{design}.html?{q}")
    _wait_for(driver, "progress")


def _set_slider(driver, k: int, value: int):
    from selenium.webdriver.common.keys import Keys

    s = driver.find_element("id", f"slider-{k}")
    s.click()  # a click moves the thumb (and counts as touching it)
    s.send_keys(Keys.HOME)
    for _ in range(value):
        s.send_keys(Keys.ARROW_RIGHT)


def _results_csv(path: Path, sess: dict, posted: str):
    with open(path, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["HITId", "AssignmentId", "WorkerId", "AssignmentStatus", "WorkTimeInSeconds",
                    "LifetimeApprovalRate", "Input.session_id", "Answer.ratings"])
        w.writerow(["H1", "TESTASSIGN", "W1", "Submitted", "600", "100% (500/500)", sess["session"], posted])


def test_parallel_sliders_must_all_move_and_post_what_import_reads(browser, tmp_path):
    driver, server, studies = browser
    key, sess = studies["parallel"]
    server.posts.clear()
    _open(driver, server, "parallel")
    assert driver.execute_script("return window.__xss === undefined")
    assert driver.find_element("id", "video-0").get_attribute("src") in ("", None)
    assert "<b>" in driver.find_element("id", "question").text  # the question is text, not markup
    n_pages = len(sess["pages"])
    assert driver.find_element("id", "progress").text == f"Page 1 of {n_pages}"
    driver.find_element("id", "next-btn").click()
    assert "Move every slider" in driver.find_element("id", "messages").text
    assert driver.find_element("id", "progress").text == f"Page 1 of {n_pages}"
    expected = {}
    for i, page in enumerate(sess["pages"]):
        sliders = driver.find_elements("css selector", "#stimuli input[type=range]")
        assert len(sliders) == len(page["stimuli"])
        for k, sid in enumerate(page["stimuli"]):
            if i == 0 and k == len(page["stimuli"]) - 1:
                # all but one moved: still refused
                driver.find_element("id", "next-btn").click()
                assert "Move every slider" in driver.find_element("id", "messages").text
            value = 2 + 3 * k + i
            _set_slider(driver, k, value)
            assert driver.find_element("id", f"value-{k}").text == str(value)
            expected[(page["page"], sid)] = value
        if i < n_pages - 1:
            driver.find_element("id", "next-btn").click()
            assert driver.find_element("id", "progress").text == f"Page {i + 2} of {n_pages}"
    # back to page 1: the values are kept
    driver.execute_script("window.tgtStudy.go(0)")
    assert driver.find_element("id", "value-0").text == str(expected[(sess["pages"][0]["page"], sess["pages"][0]["stimuli"][0])])
    driver.execute_script(f"window.tgtStudy.go({n_pages - 1})")
    assert server.posts == []
    driver.find_element("id", "comment").send_keys("fine")
    driver.find_element("id", "submit-btn").click()
    _wait_for(driver, "done")
    assert len(server.posts) == 1
    path, form = server.posts[0]
    assert path == "/mturk/externalSubmit" and form["assignmentId"] == ["TESTASSIGN"]
    posted = form["ratings"][0]
    answer = json.loads(posted)
    assert answer["session"] == sess["session"] and answer["comment"] == "fine"
    f = tmp_path / "results.csv"
    _results_csv(f, sess, posted)
    ratings, checks, _, report, counts = import_study(f, key, FilterParams(min_approved=0, min_approval_rate=0,
                                                                            min_work_time_s=0, attention_min_agreement=0))
    assert counts["assignments"] == 1 and "answer (" not in report
    got = {(r.page, r.stimulus): r.rating for r in ratings.itertuples()}
    assert got == {k: float(v) for k, v in expected.items()}
    assert set(checks["check"]) == {"mismatch", "given"}


def test_parallel_submit_refused_until_every_page_is_rated(browser):
    driver, server, studies = browser
    key, sess = studies["parallel"]
    server.posts.clear()
    _open(driver, server, "parallel")
    driver.find_element("id", "slider-1").click()  # the thumb clicked where it stands: rated 50
    assert driver.find_element("id", "value-1").text == "50"
    _set_slider(driver, 0, 30)
    driver.execute_script(f"window.tgtStudy.go({len(sess['pages']) - 1})")
    driver.find_element("id", "submit-btn").click()
    assert "Pages not finished: 1, 2" in driver.find_element("id", "messages").text
    assert driver.find_element("id", "progress").text.startswith("Page 1 ")
    assert server.posts == []


def test_pairwise_choices_post_what_import_reads(browser, tmp_path):
    driver, server, studies = browser
    key, sess = studies["pairwise"]
    server.posts.clear()
    _open(driver, server, "pairwise")
    driver.find_element("id", "next-btn").click()
    assert "Choose Left" in driver.find_element("id", "messages").text
    expected = {}
    for i, page in enumerate(sess["pages"]):
        c = ("left", "none", "right")[i % 3]
        driver.find_element("id", f"choice-{c}").click()
        expected[page["page"]] = {"left": page["stimuli"][0], "right": page["stimuli"][1], "none": "none"}[c]
        if i < len(sess["pages"]) - 1:
            driver.find_element("id", "next-btn").click()
            assert not driver.find_element("id", "choice-left").is_selected()  # a new page starts unanswered
    driver.find_element("id", "submit-btn").click()
    _wait_for(driver, "done")
    posted = server.posts[0][1]["ratings"][0]
    f = tmp_path / "results.csv"
    _results_csv(f, sess, posted)
    ratings, _, _, report, _ = import_study(f, key, FilterParams(min_approved=0, min_approval_rate=0,
                                                                  min_work_time_s=0, attention_min_agreement=0))
    got = ratings.groupby("page")["choice"].first().to_dict()
    assert got == expected


def test_local_mode_shows_the_answer(browser):
    driver, server, studies = browser
    key, sess = studies["parallel"]
    server.posts.clear()
    _open(driver, server, "parallel", submit=False)
    for i, page in enumerate(sess["pages"]):
        driver.execute_script(f"window.tgtStudy.go({i})")
        for k in range(len(page["stimuli"])):
            _set_slider(driver, k, 1)
    driver.find_element("id", "submit-btn").click()
    shown = json.loads(driver.find_element("id", "local-output").text)
    assert len(shown["pages"]) == len(sess["pages"]) and server.posts == []
