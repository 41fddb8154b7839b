"""A corpus in BEAT's take layout (`tgt export beat`): per segment `<take>.bvh` (its 3D), `<take>.wav` (its speech),
`<take>.TextGrid` (its words, as the Montreal Forced Aligner writes them: long format, tier `words`, empty
intervals between words) and `<take>.txt` (its gestures as BEAT semantic labels), side by side, so that tools
built for BEAT read a tgt corpus, and `tgt ingest source=beat` reads it back.

The labels are written in BEAT's form (`type<TAB>start<TAB>end<TAB>duration<TAB>score[<TAB>keyword]`, CRLF, as
`../shared/realdata/beat/10_kieks_0_74_74.txt`): Beat -> `01_beat_align` (score 0.1, BEAT's beat score),
Imagistic -> its own BEAT label when it came from one (`source_label`), else `05_iconic_m` with score 0.5 and its
representative words as the keyword, No-Gesture -> `00_nogesture`. The round trip through `source=beat`'s
default mapping gives the same types and representative words (tests/export/test_export_beat.py). Take names
are BEAT's `<speaker number>_<speaker name>_0_<k>_<k>` (letters only in the name, as BEAT's file names have),
recorded with the segment each came from in `takes.csv`. Pure text builders here; the command is in
beat_stage.py."""

from __future__ import annotations

import re

BEAT_SCORE = 0.1  # BEAT's label files give beat spans this score (10_kieks: every 01_beat_align line)
IMAGISTIC_LABEL, IMAGISTIC_SCORE = "05_iconic_m", 0.5
NONE_LABEL = "00_nogesture"
MIN_WORD_S = 0.001


def speaker_name(speaker: str) -> str:
    """Letters only (BEAT's take names: `2_scott_...`); 'speaker' when none is left."""
    return re.sub(r"[^A-Za-z]", "", str(speaker)).lower() or "speaker"


def take_names(segments) -> dict[str, str]:
    """{segment id: take name}: speakers numbered in order of appearance, takes numbered per speaker."""
    speakers: dict[str, int] = {}
    per: dict[str, int] = {}
    out = {}
    for s in segments:
        spk = str(s.speaker or s.video)
        n = speakers.setdefault(spk, len(speakers) + 1)
        k = per[spk] = per.get(spk, 0) + 1
        out[s.id] = f"{n}_{speaker_name(spk)}_0_{k}_{k}"
    return out


def _q(text: str) -> str:
    return '"' + str(text).replace('"', '""') + '"'


def textgrid_text(words, start: float, duration: float) -> str:
    """A long-format TextGrid of the words (times relative to `start`), tier `words`, silence as empty
    intervals, spanning 0..duration."""
    items, t = [], 0.0
    for w in words:
        a, b = max(0.0, w.start - start), min(duration, w.end - start)
        a = max(a, t)
        if a >= duration:
            continue
        b = min(duration, max(b, a + MIN_WORD_S))  # Praat intervals need xmin < xmax: a zero-length word
        # (TTS timings have them) gets a millisecond, taken from the pause or the next word
        if a > t + 1e-6:
            items.append((t, a, ""))
        items.append((a, b, w.text))
        t = b
    if duration > t + 1e-6 or not items:
        items.append((t, max(duration, t), ""))
    lines = ['File type = "ooTextFile"', 'Object class = "TextGrid"', "", "xmin = 0.0", f"xmax = {duration:.6g}",
             "tiers? <exists>", "size = 1", "item []:", "\titem [1]:", '\t\tclass = "IntervalTier"',
             '\t\tname = "words"', "\t\txmin = 0.0", f"\t\txmax = {duration:.6g}",
             f"\t\tintervals: size = {len(items)}"]
    for i, (a, b, text) in enumerate(items, 1):
        lines += [f"\t\t\tintervals [{i}]:", f"\t\t\t\txmin = {a:.6g}", f"\t\t\t\txmax = {b:.6g}",
                  f"\t\t\t\ttext = {_q(text)}"]
    return "\n".join(lines) + "\n"


def sem_text(gestures, start: float, duration: float) -> str:
    """The segment's gestures as a BEAT semantic-label file (times relative to `start`, cut to 0..duration)."""
    rows = []
    for g in sorted(gestures, key=lambda g: g.start):
        a, b = max(0.0, g.start - start), min(duration, g.end - start)
        if b <= a:
            continue
        keyword = ""
        if g.type == "Beat":
            label, score = "01_beat_align", BEAT_SCORE
        elif g.type == "Imagistic":
            own = str(getattr(g, "source_label", "") or "")
            label = own if own and not own.startswith(("00", "01")) else IMAGISTIC_LABEL
            given = getattr(g, "source_score", None)
            score = float(given) if own and given is not None and given == given else IMAGISTIC_SCORE
            keyword = " ".join(g.words or ())
        else:
            label, score = NONE_LABEL, 0.0
        cols = [label, f"{a:.3f}", f"{b:.3f}", f"{b - a:.3f}", f"{score:g}"] + ([keyword] if keyword else [])
        rows.append("\t".join(cols))
    return "".join(r + "\r\n" for r in rows)
