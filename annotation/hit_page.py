"""The HIT page: one self-contained HTML file (no external assets) with the clip's video and audio, a
timeline on which the worker marks gesture spans, a type for each span, clickable transcript words for the
representative words of imagistic spans, and instructions with McNeill's definitions.

Per-clip values travel in hidden <textarea>s: their content is RCDATA, so neither an MTurk `${...}`
substitution nor our own (HTML-escaped) fill can open a tag, and the script reads them as plain text and
writes words into the page with textContent only. The answer follows docs/formats/mturk-hit.md.

The page's CSS, script, instructions and body are package data in annotation/assets/hit_page/; this module
only puts them together with the per-clip values.
"""

from __future__ import annotations

import html
from functools import cache
from importlib.resources import files

FIELDS = ("clip_id", "video_url", "audio_url", "duration", "transcript")


@cache  # an export renders one preview per clip
def asset(name: str) -> str:
    """One file of annotation/assets/hit_page/, read as package data (so an installed wheel finds it too).
    The files are inserted verbatim: their leading blank line is part of the page's layout."""
    # Anchored on the data package itself: under pytest the name `annotation` alone is tests/annotation.
    return (files("annotation.assets.hit_page") / name).read_text(encoding="utf-8")


# Shared with the rating study's page (evaluation/study/page.py): the answer, as JSON in the hidden field `fieldId`,
# is posted to MTurk's externalSubmit when the page was opened with turkSubmitTo, refused in preview, and shown on
# the page in local use (no turkSubmitTo). Needs the page's $, param and message and #assignmentId, #hit-form,
# #local-output.
SUBMIT_JS = asset("submit.js")


def _carriers(values: dict[str, str]) -> str:
    return "\n".join(f'<textarea id="hit-{name.replace("_", "-")}" hidden readonly>{values[name]}</textarea>'
                     for name in FIELDS)


def render_page(values: dict[str, str] | None = None, title: str = "Mark the gestures in this clip") -> str:
    """The whole page. values=None gives the MTurk template with `${clip_id}`-style placeholders; otherwise
    the given per-clip values are HTML-escaped into the page (a preview for local use and tests)."""
    if values is None:
        carried = {name: "${" + name + "}" for name in FIELDS}
    else:
        missing = [f for f in FIELDS if f not in values]
        if missing:
            raise KeyError(f"page values missing {missing}")
        carried = {name: html.escape(str(values[name]), quote=True) for name in FIELDS}
    body = asset("body.html").replace("__INSTRUCTIONS__", asset("instructions.html"))
    js = asset("page.js").replace("__SUBMIT_JS__", SUBMIT_JS)
    css = asset("page.css")
    return ("<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n"
            "<meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">\n"
            f"<title>{html.escape(title)}</title>\n<style>{css}</style>\n</head>\n<body>\n"
            f"{_carriers(carried)}\n{body}\n<script>{js}</script>\n</body>\n</html>\n")


def html_question(page: str, frame_height: int = 0) -> str:
    """Wrap a filled page as an MTurk HTMLQuestion (for CreateHIT through the API)."""
    if "]]>" in page:
        raise ValueError("page contains ']]>' and cannot sit in a CDATA section")
    return ('<HTMLQuestion xmlns="http://mechanicalturk.amazonaws.com/AWSMechanicalTurkDataSchemas/2011-11-11/'
            'HTMLQuestion.xsd">\n<HTMLContent><![CDATA[\n' + page + ']]></HTMLContent>\n'
            f'<FrameHeight>{int(frame_height)}</FrameHeight>\n</HTMLQuestion>\n')
