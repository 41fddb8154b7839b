"""The rating HIT page: one self-contained HTML file (no external assets; only the videos are fetched).

parallel: one page per speech item, its stimuli side by side, a 0-100 slider under each (labelled Bad .. Excellent
like the GENEA interface). A slider starts untouched (no value, greyed); the rater must move every slider of a page
before going on, and every page before submitting. pairwise: two videos and the GENEA leaderboard's five levels
(Left clearly / slightly better, They are equal, Right slightly / clearly better) with its reasons (checkboxes,
at least one unless equal; "Other" needs its text), or with answers=three Left / No preference / Right.

Per-HIT values (session id, pages) travel in hidden <textarea>s (RCDATA: neither MTurk's `${...}` substitution nor
our HTML-escaped fill can open a tag); the script reads them as text, sets video URLs only when they are http(s) or
relative, and writes text with textContent only. The answer is one form field, `ratings`: JSON
{"session", "design", "pages": {page: {stimulus: rating}} (parallel) or {page: {"choice": stimulus | "none"}}
(pairwise; five levels add "level": the leaderboard's vote value, "strength": strong | weak | "", "reasons":
[values], "other_reason": text), "comment"}; `tgt study import` reads `Answer.ratings`.
"""

from __future__ import annotations

import html
import json

from annotation.hit_page import SUBMIT_JS

FIELDS = ("session_id", "pages")
ANSWER_FIELD = "ratings"


def safe_json(obj) -> str:
    """JSON whose <, > and & are JSON escapes: the cell cannot form markup however a layout substitutes it."""
    text = json.dumps(obj, ensure_ascii=False, separators=(",", ":"))
    return text.replace("<", "\\u003c").replace(">", "\\u003e").replace("&", "\\u0026")


CSS = r"""
body { font-family: system-ui, -apple-system, "Segoe UI", Roboto, sans-serif; margin: 0 auto; max-width: 1200px;
       padding: 12px 16px 40px; color: #1f2937; }
h1 { font-size: 1.25em; margin: 4px 0 8px; }
#question { font-size: 1.15em; font-weight: 600; margin: 10px 0; }
details#instructions { background: #f8fafc; border: 1px solid #cbd5e1; border-radius: 6px; padding: 6px 12px; }
#banner { background: #fef3c7; border: 1px solid #f59e0b; padding: 6px 10px; border-radius: 6px; margin: 8px 0; }
#progress { color: #475569; margin: 6px 0; }
#stimuli { display: flex; flex-wrap: wrap; gap: 14px; justify-content: center; }
.card { border: 1px solid #cbd5e1; border-radius: 8px; padding: 8px; width: 220px; background: #fff; }
.card.pair { width: 380px; }
.card h2 { font-size: 1em; margin: 0 0 6px; text-align: center; }
.card video { width: 100%; background: #e2e8f0; border-radius: 4px; }
.rating { margin-top: 8px; }
.rating input[type=range] { width: 100%; }
.rating input.untouched { opacity: 0.35; }
.scale { display: flex; justify-content: space-between; font-size: 0.72em; color: #64748b; }
.value { text-align: center; font-weight: 600; min-height: 1.2em; }
#choice { text-align: center; margin: 14px 0; font-size: 1.05em; }
#choice label { margin: 0 14px; }
#choice.five label { margin: 0 8px; white-space: nowrap; }
#reasons { max-width: 760px; margin: 10px auto; text-align: left; border: 1px solid #cbd5e1; border-radius: 6px; }
#reasons.disabled { background: #f0f0f0; color: #94a3b8; }
#reasons label { display: block; margin: 4px 0; white-space: normal; }
#reasons input[type=text] { width: 95%; margin: 2px 0 4px 22px; }
#nav { display: flex; gap: 10px; justify-content: center; margin: 16px 0; }
button { font-size: 1em; padding: 6px 16px; }
#messages { color: #b91c1c; white-space: pre-line; text-align: center; min-height: 1.2em; }
#local-output { white-space: pre-wrap; background: #f1f5f9; padding: 8px; font-size: 0.8em; }
"""

BODY = r"""
<h1>__TITLE__</h1>
<div id="banner" hidden></div>
<details id="instructions" open><summary>Instructions</summary>
__INSTRUCTIONS__
</details>
<div id="question">__QUESTION__</div>
<div id="progress"></div>
<div id="stimuli"></div>
<div id="choice" hidden>
__CHOICES__
</div>
<div id="messages"></div>
<form id="hit-form" method="POST" action="#">
  <input type="hidden" name="assignmentId" id="assignmentId" value="">
  <input type="hidden" name="ratings" id="ratings" value="">
  <div id="nav">
    <button type="button" id="prev-btn">Previous page</button>
    <button type="button" id="next-btn">Next page</button>
    <button type="submit" id="submit-btn" hidden>Submit</button>
  </div>
  <p id="comment-box" hidden><label>Comments (optional):<br><textarea id="comment" rows="2" cols="70" maxlength="2000"></textarea></label></p>
</form>
<pre id="local-output" hidden></pre>
"""

INSTRUCTIONS = {
    "parallel": """<p>Each page shows several short videos of the same speech, each with a different motion of the same
figure. Watch every video (with sound), then move <b>every</b> slider to rate it from 0 (bad) to 100
(excellent). Rate the videos of a page relative to each other: use the whole scale. Some pages check that you
watch the videos to the end; follow any instruction you see in a video.</p>""",
    "pairwise": """<p>Each page shows two short videos of the same speech, each with a different motion of the same
figure. Watch both (with sound), then choose the better one, or <i>No preference</i> when you cannot tell them
apart. Some pages check that you watch the videos to the end; follow any instruction you see in a video.</p>""",
    "pairwise_five": """<p>Each page shows two short videos of the same speech, each with a different motion of the
same figure. Watch both (with sound), then say how they compare: left or right <i>clearly</i> better, left or right
<i>slightly</i> better, or <i>They are equal</i> when you cannot tell them apart.__REASONS_HELP__ Some pages check
that you watch the videos to the end; follow any instruction you see in a video.</p>""",
}
THREE_CHOICES = """  <label><input type="radio" name="choice" id="choice-left" value="left"> Left is better</label>
  <label><input type="radio" name="choice" id="choice-none" value="none"> No preference</label>
  <label><input type="radio" name="choice" id="choice-right" value="right"> Right is better</label>"""

JS = r"""
(function () {
  "use strict";
  var DESIGN = "__DESIGN__";
  var FIVE = DESIGN === "pairwise" && "__ANSWERS__" === "five";
  var EQUAL = "TheyAreEqual", OTHER = "__OTHER__";
  var LEVELS = ["LeftClearlyBetter", "LeftSlightlyBetter", EQUAL, "RightSlightlyBetter", "RightClearlyBetter"];
  function $(id) { return document.getElementById(id); }
  function carrier(name) { var e = $("hit-" + name); return e ? e.value : ""; }
  function param(name) {
    var m = new RegExp("[?&]" + name + "=([^&#]*)").exec(window.location.search);
    return m ? decodeURIComponent(m[1].replace(/\+/g, " ")) : "";
  }
  function safeUrl(u) { u = String(u || ""); return (/^https?:\/\//i.test(u) || !/^[a-z][a-z0-9+.-]*:/i.test(u)) ? u : ""; }
  function el(tag, cls, text) { var e = document.createElement(tag); if (cls) e.className = cls; if (text !== undefined) e.textContent = text; return e; }
  function message(t) { $("messages").textContent = t; }
  var LETTERS = "ABCDEFGHIJKLMNOPQRSTUVWXYZ";
  var state = {page: 0, answers: {}};
  var pages = [], session = "";

  function load() {
    try { pages = JSON.parse(carrier("pages")); session = carrier("session-id"); }
    catch (e) { message("This HIT could not be loaded (bad page data)."); return false; }
    if (!Array.isArray(pages) || !pages.length) { message("This HIT has no pages."); return false; }
    pages.forEach(function (p) {
      var a = {};
      if (DESIGN === "parallel") p.stimuli.forEach(function (s) { a[String(s.id)] = null; });
      else if (FIVE) { a.choice = null; a.level = null; a.strength = null; a.reasons = []; a.other_reason = ""; }
      else a.choice = null;
      state.answers[String(p.page)] = a;
    });
    return true;
  }
  function reasonBoxes() {
    return Array.prototype.slice.call(document.querySelectorAll("#reasons input[type=checkbox]"));
  }
  function reasonsDone(a) {
    if (!reasonBoxes().length || a.level === EQUAL) return true;
    if (!a.reasons.length) return false;
    return a.reasons.indexOf(OTHER) < 0 || a.other_reason.replace(/\s+/g, "") !== "";
  }
  function pageDone(i) {
    var a = state.answers[String(pages[i].page)];
    if (FIVE) return a.level !== null && reasonsDone(a);
    return Object.keys(a).every(function (k) { return a[k] !== null; });
  }
  function render() {
    var p = pages[state.page], box = $("stimuli"), a = state.answers[String(p.page)];
    box.textContent = "";
    $("progress").textContent = "Page " + (state.page + 1) + " of " + pages.length;
    p.stimuli.forEach(function (s, k) {
      var card = el("div", "card" + (DESIGN === "pairwise" ? " pair" : ""));
      card.id = "card-" + k; card.setAttribute("data-stimulus", String(s.id));
      card.appendChild(el("h2", "", DESIGN === "pairwise" ? (k === 0 ? "Left" : "Right") : "Video " + LETTERS[k]));
      var v = el("video"); v.controls = true; v.preload = "metadata"; v.setAttribute("playsinline", "");
      v.id = "video-" + k; var url = safeUrl(s.video); if (url) v.src = url;
      card.appendChild(v);
      if (DESIGN === "parallel") {
        var r = el("div", "rating"), inp = el("input"), val = el("div", "value");
        inp.type = "range"; inp.min = "0"; inp.max = "100"; inp.step = "1"; inp.id = "slider-" + k;
        inp.setAttribute("aria-label", "rating of video " + LETTERS[k]);
        var cur = a[String(s.id)];
        inp.value = cur === null ? "50" : String(cur); inp.className = cur === null ? "untouched" : "touched";
        val.id = "value-" + k; val.textContent = cur === null ? "not rated yet" : String(cur);
        var onMove = function () {
          a[String(s.id)] = parseInt(inp.value, 10); inp.className = "touched"; val.textContent = inp.value; message("");
          nav();
        };
        // a click on the thumb where it stands (a rating of 50) changes no value, so click counts too
        inp.addEventListener("input", onMove); inp.addEventListener("change", onMove); inp.addEventListener("click", onMove);
        var scale = el("div", "scale");
        ["Bad", "Poor", "Fair", "Good", "Excellent"].forEach(function (t) { scale.appendChild(el("span", "", t)); });
        r.appendChild(inp); r.appendChild(scale); r.appendChild(val); card.appendChild(r);
      }
      box.appendChild(card);
    });
    if (FIVE) {
      $("choice").hidden = false;
      LEVELS.forEach(function (lv) { $("level-" + lv).checked = a.level === lv; });
      showReasons(a);
    } else if (DESIGN === "pairwise") {
      $("choice").hidden = false;
      ["left", "none", "right"].forEach(function (c) {
        var r = $("choice-" + c);
        var chosen = a.choice === null ? null : (a.choice === "none" ? "none" : (a.choice === String(p.stimuli[0].id) ? "left" : "right"));
        r.checked = chosen === c;
      });
    }
    nav();
  }
  function nav() {
    var last = state.page === pages.length - 1;
    $("prev-btn").disabled = state.page === 0;
    $("next-btn").hidden = last; $("submit-btn").hidden = !last; $("comment-box").hidden = !last;
  }
  function choose(c) {
    var p = pages[state.page], a = state.answers[String(p.page)];
    a.choice = c === "none" ? "none" : String(p.stimuli[c === "left" ? 0 : 1].id);
    message("");
  }
  function showReasons(a) {
    var box = $("reasons"); if (!box) return;
    var off = a.level === null || a.level === EQUAL;
    box.className = off ? "disabled" : "";
    reasonBoxes().forEach(function (c) { c.disabled = off; c.checked = a.reasons.indexOf(c.value) >= 0; });
    var t = $("other-reason"); if (t) { t.disabled = off; t.value = a.other_reason; }
  }
  function chooseLevel(lv) {
    var p = pages[state.page], a = state.answers[String(p.page)];
    a.level = lv;
    a.choice = lv === EQUAL ? "none" : String(p.stimuli[lv.indexOf("Left") === 0 ? 0 : 1].id);
    a.strength = lv === EQUAL ? "" : (lv.indexOf("Clearly") >= 0 ? "strong" : "weak");
    if (lv === EQUAL) { a.reasons = []; a.other_reason = ""; }  // the leaderboard asks no reason for a tie
    showReasons(a); message("");
  }
  function toggleReason() {
    var a = state.answers[String(pages[state.page].page)];
    a.reasons = reasonBoxes().filter(function (c) { return c.checked; }).map(function (c) { return c.value; });
    if (a.reasons.indexOf(OTHER) < 0) { a.other_reason = ""; var t = $("other-reason"); if (t) t.value = ""; }
    message("");
  }
  function missing(i) {
    if (FIVE) {
      var a = state.answers[String(pages[i].page)];
      if (a.level === null) return "Choose how the left and right videos compare before going on.";
      return "Choose at least one reason (and describe 'Other' when you choose it) before going on.";
    }
    return DESIGN === "parallel" ? "Move every slider on this page to rate each video before going on." :
      "Choose Left, No preference or Right before going on.";
  }
  function next() {
    if (!pageDone(state.page)) { message(missing(state.page)); return; }
    if (state.page < pages.length - 1) { state.page += 1; render(); window.scrollTo(0, 0); }
  }
  function prev() { if (state.page > 0) { state.page -= 1; message(""); render(); } }
  function answer() {
    var out = {};
    pages.forEach(function (p) { out[String(p.page)] = state.answers[String(p.page)]; });
    return {session: session, design: DESIGN, pages: out, comment: $("comment").value};
  }
  function problems() {
    var bad = [];
    pages.forEach(function (p, i) { if (!pageDone(i)) bad.push(i + 1); });
    return bad;
  }
  function onSubmit(ev) {
    var bad = problems();
    if (bad.length) {
      ev.preventDefault();
      message("Pages not finished: " + bad.join(", ") + ". " + missing(bad[0] - 1));
      state.page = bad[0] - 1; render(); return;
    }
    submitAnswer(ev, "ratings", answer());
  }
__SUBMIT_JS__  function init() {
    if (!load()) { $("submit-btn").disabled = true; $("next-btn").disabled = true; return; }
    if (param("assignmentId") === "ASSIGNMENT_ID_NOT_AVAILABLE") {
      var b = $("banner"); b.hidden = false; b.textContent = "Preview: accept the HIT to start rating.";
    }
    if (FIVE) {
      LEVELS.forEach(function (lv) { $("level-" + lv).addEventListener("change", function () { chooseLevel(lv); }); });
      reasonBoxes().forEach(function (c) { c.addEventListener("change", toggleReason); });
      var t = $("other-reason");
      if (t) t.addEventListener("input", function () {
        var a = state.answers[String(pages[state.page].page)];
        a.other_reason = t.value;
        if (t.value && a.reasons.indexOf(OTHER) < 0) {  // typing a reason chooses "Other"
          var o = $("reason-" + OTHER); if (o) { o.checked = true; toggleReason(); a.other_reason = t.value; }
        }
        message("");
      });
    } else if (DESIGN === "pairwise") {
      ["left", "none", "right"].forEach(function (c) { $("choice-" + c).addEventListener("change", function () { choose(c); }); });
    }
    $("next-btn").addEventListener("click", next);
    $("prev-btn").addEventListener("click", prev);
    $("hit-form").addEventListener("submit", onSubmit);
    window.tgtStudy = {state: state, pages: pages, answer: answer, problems: problems, go: function (i) { state.page = i; render(); }};
    render();
  }
  if (document.readyState === "loading") document.addEventListener("DOMContentLoaded", init); else init();
})();
"""


def page_options(key: dict) -> dict:
    """render_page's answer settings from a study key (a key without them: the three-level pairwise page)."""
    from .pairwise_votes import key_answers

    return {"answers": key_answers(key) or "three", "reasons": list(key.get("reasons") or [])}


def _choices(answers: str, reasons: list[dict]) -> str:
    """The pairwise answer's controls: three radios, or five radios and the reasons' checkboxes."""
    from .pairwise_votes import LEVEL_LABELS, LEVELS

    if answers != "five":
        return THREE_CHOICES
    e = html.escape
    out = ['  <div id="levels">'] + [
        f'  <label><input type="radio" name="level" id="level-{lv}" value="{lv}"> {e(LEVEL_LABELS[lv])}</label>'
        for lv in LEVELS] + ["  </div>"]
    if reasons:
        out.append('  <fieldset id="reasons" class="disabled"><legend>What made the better video better? '
                   '(choose every reason that applies)</legend>')
        for k, r in enumerate(reasons):
            v = e(r["value"], quote=True)
            out.append(f'    <label><input type="checkbox" id="reason-{v}" value="{v}" disabled> '
                       f'{e(r["label"])}</label>')
            if k == len(reasons) - 1:
                out.append('    <input type="text" id="other-reason" maxlength="2000" disabled '
                           'placeholder="Please specify the reason..." aria-label="other reason">')
        out.append("  </fieldset>")
    return "\n".join(out)


def render_page(design: str, question: str, values: dict[str, str] | None = None,
                title: str = "Rate the gestures of a speaking figure", options: dict | None = None) -> str:
    """The whole page. values=None: the MTurk template with `${session_id}`, `${pages}` placeholders; else the
    given per-HIT values HTML-escaped into the page (a preview for local use and tests). options (pairwise):
    {"answers": five | three, "reasons": [{value, label}]} (page_options(key)); None: the three-level page."""
    if values is None:
        carried = {name: "${" + name + "}" for name in FIELDS}
    else:
        carried = {name: html.escape(str(values[name]), quote=True) for name in FIELDS}
    carriers = "\n".join(f'<textarea id="hit-{n.replace("_", "-")}" hidden readonly>{carried[n]}</textarea>'
                         for n in FIELDS)
    if design not in ("parallel", "pairwise"):
        raise ValueError(f"design must be parallel or pairwise, got {design!r}")
    options = options or {}
    answers = options.get("answers") or "three"
    if answers not in ("five", "three"):
        raise ValueError(f"answers must be five or three, got {answers!r}")
    reasons = list(options.get("reasons") or []) if answers == "five" else []
    instructions = INSTRUCTIONS[design]
    if design == "pairwise" and answers == "five":
        instructions = INSTRUCTIONS["pairwise_five"].replace("__REASONS_HELP__", (
            " Unless they are equal, tick every reason that made the better one better." if reasons else ""))
    body = (BODY.replace("__INSTRUCTIONS__", instructions).replace("__CHOICES__", _choices(answers, reasons))
            .replace("__TITLE__", html.escape(title)).replace("__QUESTION__", html.escape(question)))
    other = reasons[-1]["value"] if reasons else ""
    if not all(isinstance(r.get("value"), str) and r["value"].isidentifier() for r in reasons):
        raise ValueError("reason values must be identifiers (they become element ids and a script constant)")
    js = (JS.replace("__DESIGN__", design).replace("__ANSWERS__", answers).replace("__OTHER__", other)
          .replace("__SUBMIT_JS__", SUBMIT_JS))
    return ("<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n"
            "<meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">\n"
            f"<title>{html.escape(title)}</title>\n<style>{CSS}</style>\n</head>\n<body>\n"
            f"{carriers}\n{body}\n<script>{js}</script>\n</body>\n</html>\n")
