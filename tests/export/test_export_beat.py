"""`tgt export beat`: a corpus as BEAT takes, read back by `tgt ingest source=beat` with the same words, gesture
types and representative words, and motion within millimetres (tgt_dataset/export/beat.py)."""

from __future__ import annotations

import csv

import numpy as np
import pytest

from tgt_dataset.cli import run
from tgt_dataset.corpus import read_corpus
from tgt_dataset.export.beat import sem_text, take_names, textgrid_text
from tgt_dataset.ingest.beat_sem import DEFAULT_SEM_MAP, gestures_for, read_sem
from tgt_dataset.ingest.textgrid import textgrid_words
from tgt_dataset.records import GestureAnnotation, WordTiming


@pytest.fixture(scope="module")
def exported(tmp_path_factory):
    root = tmp_path_factory.mktemp("export_beat")
    run(["synth", f"out={root / 's'}", "talks=2", "clips_per_talk=2", "seed=5", f"work={root}", "progress=false"])
    run(["export", "beat", f"corpus={root / 's' / 'corpus'}", f"out={root / 'beat'}", f"work={root}"])
    run(["ingest", "source=beat", f"input={root / 'beat'}", f"out={root / 'back'}", f"work={root}"])
    return root


def test_the_round_trip_keeps_words_types_keywords_and_motion(exported):
    root = exported
    src, back = read_corpus(root / "s" / "corpus"), read_corpus(root / "back")
    rows = list(csv.DictReader((root / "beat" / "takes.csv").open()))
    assert len(rows) == len(back.segments()) == sum(1 for s in src.segments() if src.has_poses(s.id))
    by_take = {s.video: s for s in back.segments()}
    for r in rows:
        a, b = src.segment(r["segment"]), by_take[r["take"]]
        assert [w.text for w in a.words] == [w.text for w in b.words]
        assert np.allclose([w.start - a.start for w in a.words], [w.start - b.start for w in b.words], atol=2e-3)
        ga = [g for g in src.gestures() if g.segment == a.id]
        gb = [g for g in back.gestures() if g.segment == b.id]
        assert [g.type for g in ga] == [g.type for g in gb]
        assert [tuple(g.words) for g in ga if g.type == "Imagistic"] == \
               [tuple(g.words) for g in gb if g.type == "Imagistic"]
        assert {g.source for g in gb} == {"beat_sem"}
        m1 = np.asarray(src.pose(a.id, "3d").positions)
        m2 = np.asarray(back.pose(b.id, "3d").positions)
        assert m1.shape == m2.shape
        rel1, rel2 = m1 - m1[:, :1], m2 - m2[:, :1]
        assert np.nanmean(np.linalg.norm(rel1 - rel2, axis=-1)) < 0.01  # metres, root-relative
    assert (root / "beat" / f"{rows[0]['take']}.wav").is_file()
    # tgt's 13-joint rig has no legs: measured against a full body its centimetres read as inches
    from tgt_dataset.ingest.bvh import detect_unit, read_bvh

    assert detect_unit(read_bvh(root / "beat" / f"{rows[0]['take']}.bvh")) == "cm"
    run(["validate", str(root / "back")])


def test_take_names_read_as_beat_speakers():
    from types import SimpleNamespace as NS

    segs = [NS(id="a", speaker="spk_01", video="v"), NS(id="b", speaker="spk_01", video="v"),
            NS(id="c", speaker="Anna-2", video="w")]
    names = take_names(segs)
    assert names == {"a": "1_spk_0_1_1", "b": "1_spk_0_2_2", "c": "2_anna_0_1_1"}


def test_labels_and_words_are_beats_formats(tmp_path):
    words = [WordTiming("a", 10.2, 10.5), WordTiming("big", 10.5, 10.9), WordTiming("ball", 11.3, 11.8)]
    tg = tmp_path / "t.TextGrid"
    tg.write_text(textgrid_text(words, 10.0, 2.0))
    got, lo, hi = textgrid_words(tg)
    assert [w.text for w in got] == ["a", "big", "ball"] and (lo, hi) == (0.0, 2.0)
    assert got[2].start == pytest.approx(1.3)
    gest = [GestureAnnotation("s", 10.0, 10.9, "Beat"), GestureAnnotation("s", 10.9, 11.9, "Imagistic", ("ball",)),
            GestureAnnotation("s", 11.9, 12.0, "No-Gesture")]
    sem = tmp_path / "t.txt"
    sem.write_bytes(sem_text(gest, 10.0, 2.0).encode())
    assert sem.read_bytes().count(b"\r\n") == 3
    spans = read_sem(sem)
    assert [s["label"] for s in spans] == ["01_beat_align", "05_iconic_m", "00_nogesture"]
    back = gestures_for(spans, "s", 0.0, 2.0, DEFAULT_SEM_MAP, "No-Gesture", sem, [], "g")
    assert [g.type for g in back] == ["Beat", "Imagistic", "No-Gesture"] and back[1].words == ("ball",)


def test_words_past_the_motion_are_said_not_dropped_in_silence(tmp_path, caplog):
    import logging

    from tgt_dataset.artifacts import artifact_writer
    from tgt_dataset.corpus import write_corpus
    from tgt_dataset.testing import tiny_corpus_data

    data = tiny_corpus_data(videos=1)
    seg = data.segments[0]
    late = WordTiming("afterwards", seg.end + 5.0, seg.end + 5.4)  # past the segment's motion
    from dataclasses import replace

    data = replace(data, segments=[replace(seg, words=tuple(seg.words) + (late,))] + list(data.segments[1:]))
    with artifact_writer(tmp_path / "c", "test") as w:
        write_corpus(w, data)
    with caplog.at_level(logging.WARNING):
        run(["export", "beat", f"corpus={tmp_path / 'c'}", f"out={tmp_path / 'o'}", f"work={tmp_path}", "audio=false"])
    assert "cut to their motion" in caplog.text and f"{seg.id}: 1 word(s)" in caplog.text


def test_a_corpus_without_motion_is_refused(tmp_path):
    from tgt_dataset.errors import TgtError
    from tgt_dataset.testing import tiny_corpus

    c = tiny_corpus(tmp_path / "c", streams=())
    with pytest.raises(TgtError, match="no segment with a '3d' stream"):
        run(["export", "beat", f"corpus={c}", f"out={tmp_path / 'o'}", f"work={tmp_path}"])
    assert not (tmp_path / "o").exists()
