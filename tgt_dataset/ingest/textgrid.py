"""Praat TextGrid reader: long ("ooTextFile" with `xmin = ...` labels) and short formats, any line ends,
UTF-8 or UTF-16 (with BOM). Both formats hold the same sequence of values; the long one adds labels, so
both are read by one tokenizer that keeps only quoted strings, numbers and the `<exists>` flag."""

from __future__ import annotations

import bisect
import re
from dataclasses import dataclass
from pathlib import Path

from tgt_dataset.errors import InputError
from tgt_dataset.input_guard import excerpt, sniff_text
from tgt_dataset.records import WordTiming

# A quoted string (Praat doubles a quote inside a string), the tiers flag, or a number that is not an
# index in brackets (`item [1]:`) nor part of a label.
_TOKEN = re.compile(r'"((?:[^"]|"")*)"'
                    r"|(<exists>|<absent>)"
                    r"|(?<![\w\[.])([-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?)(?![\w\].])")
# Interval texts that mark silence or noise rather than a word (aligners write these).
SILENCE = frozenset({"", "sil", "sp", "spn", "<sil>", "<sp>", "#", "<p:>", "{sl}", "{lg}"})
WORD_TIER_NAMES = ("words", "word", "wrd", "orthography", "ortho", "transcription")


@dataclass(frozen=True)
class Tier:
    name: str
    kind: str  # "IntervalTier" or "TextTier"
    xmin: float
    xmax: float
    items: tuple  # intervals: (xmin, xmax, text); points: (time, mark)


@dataclass(frozen=True)
class TextGrid:
    xmin: float
    xmax: float
    tiers: tuple[Tier, ...]

    def tier(self, name: str) -> Tier:
        for t in self.tiers:
            if t.name == name:
                return t
        raise KeyError(name)


def decode_text(data: bytes, path) -> str:
    """Bytes -> text: UTF-16 (BOM, or NUL bytes without one), UTF-8 (with or without BOM), else Latin-1."""
    if data.startswith((b"\xff\xfe", b"\xfe\xff")):
        return data.decode("utf-16")
    if data[:2000].count(b"\x00") > len(data[:2000]) // 4:
        return data.decode("utf-16-le" if data[1:2] == b"\x00" else "utf-16-be")
    try:
        return data.decode("utf-8-sig")
    except UnicodeDecodeError:
        return data.decode("latin-1")


def _tokens(text: str) -> tuple[list, list[int]]:
    """(kind, value) tokens and the line (1-based) each starts on."""
    out, where = [], []
    for m in _TOKEN.finditer(text):
        s, flag, num = m.groups()
        if s is not None:
            out.append(("s", s.replace('""', '"')))
        elif flag is not None:
            out.append(("f", flag))
        else:
            out.append(("n", float(num)))
        where.append(m.start())
    line_starts = [0] + [i + 1 for i, c in enumerate(text) if c == "\n"]
    return out, [bisect.bisect_right(line_starts, w) for w in where]


def parse_textgrid(text: str, path="<text>") -> TextGrid:
    toks, lines = _tokens(text)
    pos = 0

    def take(kind: str, what: str):
        nonlocal pos
        if pos >= len(toks):
            raise InputError(path, f"file ends where {what} was expected")
        k, v = toks[pos]
        if k != kind:
            raise InputError(path, f"expected {what}, found {excerpt(v)}", record=f"line {lines[pos]}")
        pos += 1
        return v

    if text.startswith("ooBinaryFile"):
        raise InputError(path, "binary TextGrid: save it from Praat as a text file (long or short)")
    if len(toks) < 2 or toks[0] != ("s", "ooTextFile") or toks[1] != ("s", "TextGrid"):
        raise InputError(path, 'not a TextGrid (expected File type = "ooTextFile", Object class = "TextGrid")')
    pos = 2
    xmin, xmax = take("n", "xmin"), take("n", "xmax")
    if not xmax >= xmin:
        raise InputError(path, f"the file's xmax {xmax} is below xmin {xmin} (its time span runs backwards)",
                         record=f"line {lines[pos - 1]}")
    if pos < len(toks) and toks[pos][0] == "f":
        if take("f", "<exists>") == "<absent>":
            return TextGrid(xmin, xmax, ())
    n_tiers = int(take("n", "the number of tiers"))
    tiers = []
    for ti in range(n_tiers):
        kind = take("s", f"tier {ti + 1} class")
        name = take("s", f"tier {ti + 1} name")
        txmin, txmax = take("n", "tier xmin"), take("n", "tier xmax")
        if not txmax >= txmin:
            raise InputError(path, f"tier {excerpt(name, 40)}: xmax {txmax} is below xmin {txmin}",
                             record=f"line {lines[pos - 1]}")
        n = int(take("n", "the number of intervals or points"))
        items = []
        for i in range(n):
            where = f"tier {excerpt(name, 40)} item {i + 1}"
            if kind == "IntervalTier":
                a, b = take("n", f"{where} xmin"), take("n", f"{where} xmax")
                label = take("s", f"{where} text")
                if b < a:
                    raise InputError(path, f"interval ends before it starts ({a}..{b})", record=where)
                items.append((a, b, label))
            elif kind == "TextTier":
                items.append((take("n", f"{where} time"), take("s", f"{where} mark")))
            else:
                raise InputError(path, f"unknown tier class {excerpt(kind, 40)} (expected IntervalTier or TextTier)",
                                 record=f"tier {ti + 1}")
        tiers.append(Tier(name, kind, txmin, txmax, tuple(items)))
    return TextGrid(xmin, xmax, tuple(tiers))


def read_textgrid(path) -> TextGrid:
    p = Path(path)
    sniff_text(p, "textgrid")  # size cap; binary data (other than UTF-16 text) refused from the first KB
    try:
        data = p.read_bytes()
    except FileNotFoundError:
        raise InputError(p, "file is missing") from None
    return parse_textgrid(decode_text(data, p), p)


def word_tier(tg: TextGrid, name: str | None = None, path="<textgrid>") -> Tier:
    """The tier holding words: `name` if given, else one named like words (case-insensitive), else the only
    interval tier."""
    intervals = [t for t in tg.tiers if t.kind == "IntervalTier"]
    names = ", ".join(excerpt(t.name, 40) for t in tg.tiers[:8]) or "none"
    if len(tg.tiers) > 8:
        names += f" ... ({len(tg.tiers)} tiers)"
    if name:
        for t in intervals:
            if t.name == name:
                return t
        raise InputError(path, f"no interval tier named {excerpt(name, 40)}; tiers: {names}")
    for want in WORD_TIER_NAMES:
        for t in intervals:
            if t.name.strip().lower() == want:
                return t
    if len(intervals) == 1:
        return intervals[0]
    raise InputError(path, f"cannot tell which tier holds the words; tiers: {names}; pass tier=<name>")


def textgrid_words(path, tier: str | None = None) -> tuple[list[WordTiming], float, float]:
    """(words, xmin, xmax) of a TextGrid's word tier; silence intervals are dropped."""
    tg = read_textgrid(path)
    t = word_tier(tg, tier, path)
    words = [WordTiming(label.strip(), float(a), float(b)) for a, b, label in t.items
             if label.strip().lower() not in SILENCE]
    return words, float(tg.xmin), float(tg.xmax)
