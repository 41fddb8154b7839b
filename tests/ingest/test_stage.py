"""`tgt ingest` end to end: config -> corpus artifact + report; errors; no partial output."""

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import soundfile as sf

from tgt_dataset.cli import compose_config
from tgt_dataset.corpus import read_corpus
from tgt_dataset.errors import ArtifactExistsError, TgtError
from tgt_dataset.ingest.stage import ingest, ingest_command, params_from_config
from tgt_dataset.validate import validate_artifact

from .conftest import body25_person, write_frames

CONFIG = Path(__file__).resolve().parents[2] / "configs" / "ingest.yaml"


def cfg(tmp_path, **over):
    over.setdefault("workers", 1)
    args = [f"work={tmp_path / 'work'}"] + [f"{k}={v}" for k, v in over.items()]
    return compose_config("ingest", args)


def _video(root, name, n=100, seed=0):
    rng = np.random.default_rng(seed)
    frames = [[body25_person(rng, center=(640 + 40 * np.sin(t / 6), 360))] for t in range(n)]
    return write_frames(root / name, frames, name=name)


def _words(path, words, duration=None):
    obj = {"words": [{"word": w, "start": a, "end": b} for w, a, b in words]}
    if duration:
        obj["duration"] = duration
    path.write_text(json.dumps(obj))
    return path


def test_config_file_shape():
    text = CONFIG.read_text()
    assert text.startswith("defaults:\n  - common\n  - _self_\n")
    assert "source: ???" in text and "input: ???" in text


def test_openpose_with_words_and_audio(tmp_path, capsys):
    folder = _video(tmp_path / "op", "talk1", n=100)
    words = _words(tmp_path / "talk1.json", [("hello", 0.2, 0.6), ("there", 0.7, 1.5), ("big", 2.5, 3.0),
                                             ("world", 3.1, 3.6)])
    sf.write(tmp_path / "talk1.wav", np.zeros(16000 * 4, np.float32), 16000)
    out = tmp_path / "corpus"
    ingest_command(cfg(tmp_path, source="openpose", input=folder, out=out, words=words,
                       audio=tmp_path / "talk1.wav", split_pause=0.5))
    last = capsys.readouterr().out.strip().splitlines()[-1]
    assert last == "ingested 2 segments, 60 frames, 4 words, 0 rejected"
    c = read_corpus(out)
    assert c.segment_ids == ["talk1_000", "talk1_001"]
    s0, s1 = c.segments()
    assert [w.text for w in s0.words] == ["hello", "there"] and [w.text for w in s1.words] == ["big", "world"]
    p = c.pose("talk1_000", "2d")
    assert p.fps == 25 and p.skeleton == "openpose_body25" and p.space == "image_px"
    assert p.start == pytest.approx(0.2) and p.n_frames == 33  # frames at 0.2, 0.24, ..., 1.48
    assert validate_artifact(out) == []
    assert (out / "audio" / "talk1.wav").is_file()
    audio = pd.read_parquet(out / "audio.parquet")
    assert audio["duration"].tolist() == [4.0] and audio["sample_rate"].tolist() == [16000]
    rep = pd.read_parquet(out / "report.parquet")
    assert rep["segment"].tolist() == ["talk1_000", "talk1_001"] and rep["kept"].all()
    assert all("too short" in f for fl in rep["flags"] for f in fl)  # 33 and 27 frames < 75: reported only
    assert "talk1_000" in (out / "report.md").read_text()
    stage = json.loads((out / "_stage.json").read_text())
    assert stage["stage"] == "ingest" and stage["counts"]["frames"] == 60 and stage["inputs"]["words"]["sha256"]


def test_filters_reject_with_reasons_and_clean(tmp_path, capsys):
    root = tmp_path / "op"
    _video(root, "good", n=100)
    rng = np.random.default_rng(1)
    short = [[body25_person(rng)] for _ in range(30)]
    write_frames(root / "short", short, name="short")
    crowd = [[body25_person(rng, center=(640 + 3 * t, 360))] + [body25_person(rng, center=(100 + 120 * k, 680),
                                                                             scale=0.3, conf=0.3) for k in range(7)]
             for t in range(90)]
    write_frames(root / "crowd", crowd, name="crowd")
    out = tmp_path / "corpus"
    ingest_command(cfg(tmp_path, source="openpose", input=root, out=out, **{"filters.reject": "true",
                                                                           "clean.enabled": "true"}))
    assert capsys.readouterr().out.strip().splitlines()[-1] == "ingested 1 segments, 100 frames, 0 words, 2 rejected"
    rep = pd.read_parquet(out / "report.parquet").set_index("segment")
    assert rep.loc["good", "kept"] and not rep.loc["short", "kept"] and not rep.loc["crowd", "kept"]
    assert rep.loc["short", "reasons"][0].startswith("too short: 30 frames < 75")
    assert any(r.startswith("crowd: 8.0 people") for r in rep.loc["crowd", "reasons"])
    assert read_corpus(out).segment_ids == ["good"]
    p = read_corpus(out).pose("good", "2d")
    assert p.filled is not None and "2d_raw" not in read_corpus(out).streams("good")


def _bad_root(tmp_path):
    root = tmp_path / "op"
    _video(root, "a", n=20)
    b = _video(root, "b", n=20, seed=1)
    (b / "b_000000000007_keypoints.json").write_text("{truncated")
    _video(root, "c", n=20, seed=2)
    return root, b / "b_000000000007_keypoints.json"


@pytest.mark.parametrize("workers", [1, 2])
def test_on_error_raise_leaves_nothing_behind(tmp_path, workers):
    root, bad = _bad_root(tmp_path)
    for k in range(4):  # more videos still running in the pool when the error comes back
        _video(root, f"d{k}", n=60, seed=3 + k)
    out = tmp_path / "corpus"
    with pytest.raises(TgtError) as e:
        ingest_command(cfg(tmp_path, source="openpose", input=root, out=out, workers=workers))
    assert str(bad) in str(e.value) and "frame 7" in str(e.value)
    assert not out.exists() and not [p for p in tmp_path.iterdir() if p.name.startswith(".corpus")]


def test_on_error_skip_records_and_goes_on(tmp_path, capsys):
    root, bad = _bad_root(tmp_path)
    out = tmp_path / "corpus"
    ingest_command(cfg(tmp_path, source="openpose", input=root, out=out, on_error="skip"))
    lines = capsys.readouterr().out.strip().splitlines()
    assert lines[-1] == "ingested 2 segments, 40 frames, 0 words, 1 rejected"
    rep = pd.read_parquet(out / "report.parquet")
    err = rep[rep["error"] != ""]
    assert err["video"].tolist() == ["b"] and "frame 7" in err["error"].iloc[0]
    assert read_corpus(out).segment_ids == ["a", "c"] and validate_artifact(out) == []
    assert "Unreadable files" in (out / "report.md").read_text()


def test_refuses_to_overwrite(tmp_path):
    root = tmp_path / "op"
    _video(root, "a", n=10)
    out = tmp_path / "corpus"
    ingest_command(cfg(tmp_path, source="openpose", input=root, out=out))
    with pytest.raises(ArtifactExistsError):
        ingest_command(cfg(tmp_path, source="openpose", input=root, out=out))
    ingest_command(cfg(tmp_path, source="openpose", input=root, out=out, overwrite="true"))


def test_workers_give_identical_artifacts(tmp_path):
    root = tmp_path / "op"
    for k in range(3):
        _video(root, f"v{k}", n=30, seed=k)
    params = params_from_config(cfg(tmp_path, source="openpose", input=root, out=tmp_path / "x"))
    ingest("openpose", root, tmp_path / "one", params, workers=1)
    ingest("openpose", root, tmp_path / "two", params, workers=2)
    for f in sorted(p.relative_to(tmp_path / "one") for p in (tmp_path / "one").rglob("*") if p.is_file()):
        if f.name != "_stage.json":
            assert (tmp_path / "one" / f).read_bytes() == (tmp_path / "two" / f).read_bytes(), f


def test_unknown_option_fails_loudly(tmp_path):
    c = cfg(tmp_path, source="openpose", input=tmp_path, out=tmp_path / "x")
    c["filters"]["nonsense"] = 1
    with pytest.raises(TgtError, match="filters.nonsense"):
        params_from_config(c)


def test_cli_prints_one_line_error(tmp_path):
    r = subprocess.run([sys.executable, "-m", "tgt_dataset.cli", "ingest", "source=openpose",
                        f"input={tmp_path / 'absent'}", f"out={tmp_path / 'c'}"], capture_output=True, text=True,
                       timeout=120, cwd=tmp_path)
    assert r.returncode == 1 and "Traceback" not in r.stderr and "absent" in r.stderr
    assert len(r.stderr.strip().splitlines()) == 1


def test_words_only_corpus_from_real_textgrids(real, tmp_path, capsys):
    out = tmp_path / "tg"
    ingest_command(cfg(tmp_path, source="textgrid", input=real / "word_timings" / "textgrid", out=out))
    assert capsys.readouterr().out.strip().splitlines()[-1] == "ingested 4 segments, 0 frames, 25 words, 0 rejected"
    c = read_corpus(out)
    mary = c.segment("mary")
    assert mary.start == 0.0 and mary.end == pytest.approx(1.869687) and not c.has_poses("mary")
    assert pd.read_parquet(out / "audio.parquet")["video"].tolist() == ["damon_set_test", "mary"]  # WAVs beside
    assert validate_artifact(out) == []
