"""praatio (a maintained TextGrid library) as the oracle of our TextGrid reader and of the TextGrid `tgt export
beat` writes: random grids in both of Praat's text formats, interval and point tiers, quotes and non-ASCII
labels, written by praatio and read by us, and ours read back by praatio (docs/decisions/agreement-statistics.md, "Formats")."""

from __future__ import annotations

import numpy as np
import pytest

from tgt_dataset.export.beat import textgrid_text
from tgt_dataset.ingest.textgrid import parse_textgrid, read_textgrid
from tgt_dataset.records import WordTiming

LABELS = ["the", "circle", 'say "hi"', "naïve", "über", "", "um", "日本"]


def random_grid(rng):
    from praatio import textgrid

    tg = textgrid.Textgrid()
    t_end = 20.0
    cuts = np.sort(rng.uniform(0, t_end, 12)).round(3)
    bounds = np.concatenate([[0.0], np.unique(cuts), [t_end]])
    words = [(float(a), float(b), str(rng.choice(LABELS[:-1] + ["word"]))) for a, b in zip(bounds[:-1], bounds[1:])
             if b - a > 1e-3]
    words = [w for w in words if w[2]]  # praatio leaves empty intervals implicit
    tg.addTier(textgrid.IntervalTier("words", words, 0.0, t_end))
    points = sorted({float(x) for x in rng.uniform(0.1, 19.9, 5).round(3)})
    tg.addTier(textgrid.PointTier("beats", [(p, str(rng.choice(LABELS[:5]))) for p in points], 0.0, t_end))
    return tg, words, points


@pytest.mark.parametrize("fmt", ["long_textgrid", "short_textgrid"])
def test_grids_praatio_writes_read_as_praatio_reads_them(tmp_path, fmt):
    rng = np.random.default_rng(0 if fmt == "long_textgrid" else 1)
    for n in range(10):
        tg, words, points = random_grid(rng)
        f = tmp_path / f"g{n}.TextGrid"
        tg.save(str(f), format=fmt, includeBlankSpaces=True)
        ours = read_textgrid(f)
        assert [t.name for t in ours.tiers] == ["words", "beats"]
        got = [(a, b, text) for a, b, text in ours.tier("words").items if text]
        assert len(got) == len(words)
        assert [t for _, _, t in got] == [t for _, _, t in words]
        assert np.allclose([(a, b) for a, b, _ in got], [(a, b) for a, b, _ in words], atol=1e-9)
        assert ours.tier("beats").kind == "TextTier"
        assert [p for p, _ in ours.tier("beats").items] == pytest.approx(points)


def test_the_textgrid_export_beat_writes_reads_in_praatio(tmp_path):
    from praatio import textgrid

    words = [WordTiming("so", 1.0, 1.3), WordTiming('a "big"', 1.3, 1.9), WordTiming("naïve", 2.5, 2.5),
             WordTiming("circle", 3.0, 3.6)]
    f = tmp_path / "take.TextGrid"
    f.write_text(textgrid_text(words, 0.5, 4.0), encoding="utf-8")
    tg = textgrid.openTextgrid(str(f), includeEmptyIntervals=False)
    entries = tg.getTier("words").entries
    assert [e.label for e in entries] == [w.text for w in words]
    assert [round(e.start, 6) for e in entries] == [0.5, 0.8, 2.0, 2.5]
    ours = parse_textgrid(f.read_text(encoding="utf-8"))
    assert [x[2] for x in ours.tier("words").items if x[2]] == [e.label for e in entries]
