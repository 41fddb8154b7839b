"""The HIT page in a real browser (headless Chromium + chromedriver): mark spans on the timeline, type
them, pick representative words, submit to a turkSubmitTo-style endpoint and check the posted answer."""

from __future__ import annotations

import json
import shutil
import tempfile
import threading
import urllib.parse
from http.server import SimpleHTTPRequestHandler, ThreadingHTTPServer
from pathlib import Path

import pytest

from annotation.hit import Clip, page_values
from annotation.hit_page import render_page
from annotation.spans import parse_answer

pytestmark = pytest.mark.browser

CHROMEDRIVER = Path("/usr/bin/chromedriver")
CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser")

EVIL = '<script>window.__xss = 1</script>'
EVIL2 = '</textarea><b id="injected">x</b>'
WORDS = (("we", 0.2, 0.5), ("built", 0.6, 1.0), ("a", 1.05, 1.1), ("huge", 1.2, 1.6), ("wall", 1.7, 2.1),
         (EVIL, 2.3, 2.8), (EVIL2, 3.0, 3.4), ("today", 4.0, 4.6))
DURATION = 6.0


def _driver(tmp: Path):
    if not CHROMEDRIVER.is_file() or CHROMIUM is None:
        pytest.skip("Debian chromium and chromedriver are needed (/usr/bin/chromium, /usr/bin/chromedriver)")
    webdriver = pytest.importorskip("selenium.webdriver")
    from selenium.webdriver.chrome.options import Options
    from selenium.webdriver.chrome.service import Service

    opts = Options()
    opts.binary_location = CHROMIUM
    for a in ("--headless=new", "--no-sandbox", "--disable-gpu", "--disable-background-networking",
              "--disable-component-update", "--disable-sync", "--no-first-run", "--window-size=1200,1000",
              f"--user-data-dir={tmp / 'profile'}"):
        opts.add_argument(a)
    return webdriver.Chrome(service=Service(str(CHROMEDRIVER)), options=opts)


class _Server:
    """Serves a folder and records what is POSTed to /mturk/externalSubmit."""

    def __init__(self, root: Path):
        posts = self.posts = []

        class Handler(SimpleHTTPRequestHandler):
            def __init__(self, *a, **kw):
                super().__init__(*a, directory=str(root), **kw)

            def do_POST(self):
                n = int(self.headers.get("Content-Length", 0))
                posts.append((self.path, urllib.parse.parse_qs(self.rfile.read(n).decode())))
                body = b"<html><body id='done'>thanks</body></html>"
                self.send_response(200)
                self.send_header("Content-Type", "text/html")
                self.send_header("Content-Length", str(len(body)))
                self.end_headers()
                self.wfile.write(body)

            def log_message(self, *a):
                pass

        self.httpd = ThreadingHTTPServer(("127.0.0.1", 0), Handler)
        self.url = f"http://127.0.0.1:{self.httpd.server_address[1]}"
        threading.Thread(target=self.httpd.serve_forever, daemon=True).start()

    def close(self):
        self.httpd.shutdown()
        self.httpd.server_close()


@pytest.fixture(scope="module")
def browser():
    tmp = Path(tempfile.mkdtemp(prefix="tgt-hit-"))
    clip = Clip("clip<1>&\"x\"", "seg", DURATION, WORDS)
    (tmp / "preview.html").write_text(render_page(page_values(clip)))
    server = _Server(tmp)
    driver = _driver(tmp)
    yield driver, server
    driver.quit()
    server.close()
    shutil.rmtree(tmp, ignore_errors=True)


def _open(driver, server, query="assignmentId=TESTASSIGN&hitId=H1&workerId=W1&turkSubmitTo="):
    driver.get(f"{server.url}/preview.html?{query}{urllib.parse.quote(server.url) if query.endswith('=') else ''}")
    driver.find_element("id", "tl-spans")


def _drag(driver, t0: float, t1: float):
    from selenium.webdriver.common.action_chains import ActionChains

    band = driver.find_element("id", "tl-spans")
    r = band.rect
    x0 = r["width"] * t0 / DURATION - r["width"] / 2
    x1 = r["width"] * t1 / DURATION - r["width"] / 2
    ActionChains(driver).move_to_element_with_offset(band, int(round(x0)), 0).click_and_hold() \
        .move_by_offset(int(round(x1 - x0)) // 2, 0).move_by_offset(int(round(x1 - x0)) - int(round(x1 - x0)) // 2, 0) \
        .release().perform()
    return r["width"]


def _wait_for(driver, element_id: str, seconds: float = 20.0):
    from selenium.webdriver.support.ui import WebDriverWait

    return WebDriverWait(driver, seconds).until(lambda d: d.find_elements("id", element_id))


def test_mark_type_pick_words_and_submit(browser):
    driver, server = browser
    server.posts.clear()
    _open(driver, server)
    width = _drag(driver, 1.0, 2.4)
    _drag(driver, 3.0, 5.5)
    assert len(driver.find_elements("css selector", "#tl-spans .span-box")) == 2
    driver.find_element("id", "type-0-Imagistic").click()
    driver.find_element("id", "word-3").click()  # "huge"
    driver.find_element("id", "word-4").click()  # "wall"
    driver.find_element("id", "type-1-Beat").click()
    driver.find_element("id", "comment").send_keys("ok")
    driver.find_element("id", "submit-btn").click()
    _wait_for(driver, "done")  # the endpoint's page loaded: the form was posted (navigation is asynchronous)
    assert len(server.posts) == 1
    path, form = server.posts[0]
    assert path == "/mturk/externalSubmit"
    assert form["assignmentId"] == ["TESTASSIGN"]
    answer = json.loads(form["annotation"][0])
    assert answer["clip_id"] == 'clip<1>&"x"'
    assert answer["comment"] == "ok"
    spans, _, problem = parse_answer(form["annotation"][0], duration=DURATION, n_words=len(WORDS))
    assert problem == "" and [p.problem for p in spans] == ["", ""]
    a, b = spans[0].span, spans[1].span
    tol = 2.5 * DURATION / width  # a couple of pixels
    assert (a.type, a.words) == ("Imagistic", (3, 4))
    assert abs(a.start - 1.0) < tol and abs(a.end - 2.4) < tol
    assert (b.type, b.words) == ("Beat", ())
    assert abs(b.start - 3.0) < tol and abs(b.end - 5.5) < tol


def test_incomplete_answer_is_refused(browser):
    driver, server = browser
    server.posts.clear()
    _open(driver, server)
    driver.find_element("id", "submit-btn").click()
    assert "at least one span" in driver.find_element("id", "messages").text
    _drag(driver, 0.5, 2.0)
    driver.find_element("id", "type-0-Imagistic").click()
    driver.find_element("id", "submit-btn").click()
    assert "representative word" in driver.find_element("id", "messages").text
    assert server.posts == []  # nothing was posted


def test_transcript_cannot_inject_markup(browser):
    driver, server = browser
    _open(driver, server)
    assert driver.execute_script("return window.__xss === undefined")
    assert driver.find_elements("id", "injected") == []
    assert driver.find_element("id", "word-5").get_attribute("textContent") == EVIL
    assert driver.find_element("id", "word-6").get_attribute("textContent") == EVIL2


def test_preview_mode_and_local_mode(browser):
    driver, server = browser
    server.posts.clear()
    _open(driver, server, "assignmentId=ASSIGNMENT_ID_NOT_AVAILABLE&turkSubmitTo=")
    assert "accept the HIT" in driver.find_element("id", "banner").text
    _open(driver, server, "")  # no turkSubmitTo: local use shows the answer instead of posting it
    _drag(driver, 0.5, 2.0)
    driver.find_element("id", "type-0-No-Gesture").click()
    driver.find_element("id", "submit-btn").click()
    shown = json.loads(driver.find_element("id", "local-output").text)
    assert [s["type"] for s in shown["spans"]] == ["No-Gesture"]
    assert server.posts == []


def test_keyboard_marks_and_overlap_is_clipped(browser):
    driver, server = browser
    _open(driver, server, "")
    _drag(driver, 1.0, 3.0)
    # A second drag that starts inside free time and runs into the first span stops at its edge.
    _drag(driver, 4.0, 2.0)
    spans = driver.execute_script("return window.tgtPage.state.spans.map(s => [s.start, s.end])")
    assert len(spans) == 2
    assert abs(spans[1][0] - spans[0][1]) < 1e-9  # touches, does not overlap
    driver.execute_script("window.tgtPage.seek(5.0)")
    body = driver.find_element("tag name", "body")
    body.send_keys("s")
    driver.execute_script("window.tgtPage.seek(5.8)")
    body.send_keys("e")
    body.send_keys("3")
    spans = driver.execute_script("return window.tgtPage.state.spans.map(s => [s.start, s.end, s.type])")
    assert len(spans) == 3 and spans[2][2] == "No-Gesture"
    assert abs(spans[2][0] - 5.0) < 0.05 and abs(spans[2][1] - 5.8) < 0.05
