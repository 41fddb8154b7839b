"""`tgt annotate export`: the batch files, escaping, attention checks and media."""

from __future__ import annotations

import csv
import io
import json

import numpy as np
import pytest

from annotation.hit import Clip, choose_attention, mix_rows, page_values, safe_name, transcript_json
from annotation.hit_page import FIELDS, html_question, render_page
from tgt_dataset.cli import run
from tgt_dataset.corpus import read_corpus


def test_transcript_json_round_trips_without_markup():
    words = [("<script>alert(1)</script>", 0.0, 0.5), ('say "hi" & </textarea>', 0.5, 1.0), ("naïve", 1.0, 1.25)]
    cell = transcript_json(words)
    assert "<" not in cell and ">" not in cell and "&" not in cell
    assert json.loads(cell) == [list(w) for w in words]


def test_template_and_preview_escaping():
    tpl = render_page(None)
    for f in FIELDS:
        assert "${" + f + "}" in tpl
    assert "http" not in tpl.split("<script>")[0].lower().replace("http-equiv", "")  # no external assets
    c = Clip('a"<b>', "seg", 2.0, (("</textarea><script>x()</script>", 0.0, 1.0),))
    page = render_page(page_values(c))
    assert "<script>x()" not in page and "</textarea><script>" not in page
    assert page.count("<textarea") == len(FIELDS) + 1  # the carriers + the comment box
    xml = html_question(page)
    assert xml.startswith("<HTMLQuestion") and "<![CDATA[" in xml


def test_page_assets_are_package_data(tmp_path, monkeypatch):
    """The page's CSS/JS/HTML come from annotation/assets/hit_page through importlib.resources (not from the
    working directory), and pyproject ships every one of them."""
    import fnmatch
    import tomllib
    from importlib.resources import files
    from pathlib import Path

    from annotation import hit_page

    folder = files("annotation.assets.hit_page")
    names = sorted(f.name for f in folder.iterdir())
    assert {"page.css", "page.js", "submit.js", "instructions.html", "body.html"} <= set(names)
    monkeypatch.chdir(tmp_path)  # a relative read would fail here
    hit_page.asset.cache_clear()
    page = render_page(None)
    for name in ("page.css", "instructions.html", "submit.js"):
        assert hit_page.asset(name) == (folder / name).read_text(encoding="utf-8") and hit_page.asset(name) in page
    pyproject = tomllib.loads((Path(hit_page.__file__).parents[1] / "pyproject.toml").read_text())
    globs = pyproject["tool"]["setuptools"]["package-data"]["annotation.assets.hit_page"]
    assert "annotation.assets.hit_page" in pyproject["tool"]["setuptools"]["packages"]
    assert all(any(fnmatch.fnmatch(n, g) for g in globs) for n in names)


def test_attention_rows_are_spread():
    rng = np.random.default_rng(0)
    real = [Clip(f"c{i}", f"c{i}", 1.0, ()) for i in range(40)]
    att = [Clip(f"attn_{k:03d}", "c0", 1.0, ()) for k in range(4)]
    rows = mix_rows(real, att, rng)
    pos = [i for i, r in enumerate(rows) if r.clip_id.startswith("attn_")]
    assert len(rows) == 44 and len(pos) == 4 and min(np.diff(pos)) > 4
    assert [r.clip_id for r in rows if not r.clip_id.startswith("attn_")] == [r.clip_id for r in real]
    assert len(choose_attention(["a", "b", "c"], 40, 0.05, rng)) == 2
    assert choose_attention(["a"], 40, 0.0, rng) == []


def test_safe_name():
    assert safe_name("talk0_001") == "talk0_001"
    assert safe_name("a/b") != safe_name("a_b") and "/" not in safe_name("a/b")


def test_export_batch(crowd, tmp_path, capsys):
    out = tmp_path / "batch"
    run(["annotate", "export", f"corpus={crowd.corpus}", f"out={out}", "media=false", "attention_rate=0.1",
         "media_base_url=https://bucket.example/b1"])
    line = capsys.readouterr().out.strip().splitlines()[-1]
    n = len(read_corpus(crowd.corpus))
    assert line == f"exported {n} clips and {round(0.1 * n)} attention checks to {out} (0 with media)"
    rows = list(csv.DictReader(io.StringIO((out / "input.csv").read_text())))
    assert list(rows[0]) == list(FIELDS)
    attn = [r for r in rows if r["clip_id"].startswith("attn_")]
    gold = json.loads((out / "attention_gold.json").read_text())
    assert len(attn) == len(gold) == round(0.1 * n)
    seg_of = json.loads((out / "attention_sources.json").read_text())
    c = read_corpus(crowd.corpus)
    for a in attn:
        seg = c.segment(seg_of[a["clip_id"]])
        spans = gold[a["clip_id"]]
        assert spans and all(0 <= s["start"] < s["end"] <= seg.duration + 1e-6 for s in spans)
        assert json.loads(a["transcript"])[0][0] == seg.words[0].text
    first = rows[0]
    seg = c.segment(first["clip_id"])
    t = json.loads(first["transcript"])
    assert len(t) == len(seg.words) and abs(t[0][1] - (seg.words[0].start - seg.start)) < 1e-3
    assert float(first["duration"]) == pytest.approx(seg.duration, abs=1e-3)
    assert (out / "hit.html").is_file() and len(list((out / "preview").glob("*.html"))) == len(rows)
    assert len(list((out / "question").glob("*.xml"))) == len(rows)


def test_export_media_from_poses_and_audio(tmp_path, capsys):
    """One clip with a 2D stream and a WAV: an H.264 video with sound and a cut WAV."""
    import shutil
    import soundfile as sf

    if not shutil.which("ffmpeg"):
        pytest.skip("ffmpeg is needed to encode the clip video")
    from tgt_dataset.artifacts import artifact_writer
    from tgt_dataset.corpus import CorpusData, write_corpus
    from tgt_dataset.records import PoseSequence, Segment, WordTiming

    rng = np.random.default_rng(0)
    seg = Segment("v_000", "v", "s", 1.0, 2.0, (WordTiming("hello", 1.1, 1.5),))
    pos = rng.uniform(100, 600, (25, 25, 2)).astype(np.float32)
    with artifact_writer(tmp_path / "c", "test") as w:
        write_corpus(w, CorpusData([seg], {"v_000": {"2d": PoseSequence(pos, 25.0, "openpose_body25", "image_px", start=1.0)}}))
    audio = tmp_path / "audio"
    audio.mkdir()
    sf.write(audio / "v.wav", np.zeros(16000 * 3, np.float32), 16000)
    run(["annotate", "export", f"corpus={tmp_path / 'c'}", f"out={tmp_path / 'b'}", f"audio_dir={audio}",
         "attention_rate=0"])
    assert capsys.readouterr().out.strip().endswith("(1 with media)")
    wav = tmp_path / "b" / "media" / "v_000.wav"
    assert sf.info(wav).duration == pytest.approx(1.0, abs=1e-3)
    mp4 = tmp_path / "b" / "media" / "v_000.mp4"
    assert mp4.stat().st_size > 1000
    import subprocess

    probe = subprocess.run(["ffprobe", "-v", "error", "-show_entries", "stream=codec_name", "-of", "csv=p=0", str(mp4)],
                           capture_output=True, text=True).stdout.split()
    assert "h264" in probe and "aac" in probe
    row = next(csv.DictReader(open(tmp_path / "b" / "input.csv")))
    assert row["video_url"] == "media/v_000.mp4" and row["audio_url"] == "media/v_000.wav"
