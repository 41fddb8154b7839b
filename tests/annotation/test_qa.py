"""`tgt qa annotations`: the rerun recording, and the screenshot (rerun's own under a display, else the
matplotlib timeline)."""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

import annotation.qa as qa
from tgt_dataset.cli import run

RERUN = Path(sys.executable).with_name("rerun")


@pytest.fixture(scope="module")
def annotated(crowd, imported, tmp_path_factory):
    out = tmp_path_factory.mktemp("qa") / "annotated"
    run(["annotate", "aggregate", f"annotations={imported}", f"corpus={crowd.corpus}", f"out={out}", "frames=false",
         "keep_gestures=true"])
    return out


def entities(rrd: Path) -> str:
    r = subprocess.run([str(RERUN), "rrd", "print", str(rrd)], capture_output=True, text=True, timeout=60)
    assert r.returncode == 0, r.stderr
    return r.stdout


def test_recording_and_fallback_picture(annotated, imported, tmp_path, capsys, monkeypatch):
    monkeypatch.setattr(qa, "rerun_screenshot", lambda *a, **k: False)  # as on a machine without a display
    rrd, png = tmp_path / "qa.rrd", tmp_path / "qa.png"
    run(["qa", "annotations", f"corpus={annotated}", f"annotations={imported}", f"out={rrd}", f"screenshot={png}"])
    line = capsys.readouterr().out.strip().splitlines()[-1]
    assert line.startswith(f"wrote {rrd}: segment ") and "matplotlib" in line
    assert png.stat().st_size > 10_000
    if not RERUN.is_file():
        pytest.skip("the rerun CLI is not installed beside python")
    text = entities(rrd)
    for part in ("/timeline/words", "/timeline/workers/", "/timeline/consensus/crowd_dawid_skene",
                 "/timeline/consensus/ground_truth", "/video/skeleton", "/skeleton3d/joints", "/log"):
        assert part in text, part
    assert subprocess.run([str(RERUN), "rrd", "verify", str(rrd)], capture_output=True, timeout=60).returncode == 0
    with pytest.raises(Exception, match="already exists"):
        run(["qa", "annotations", f"corpus={annotated}", f"out={rrd}"])


def test_lanes_for_a_segment(annotated, imported, crowd):
    from annotation.stage import read_judgements
    from tgt_dataset.corpus import read_corpus

    c = read_corpus(annotated)
    sid = qa.pick_segment(c, "")
    lanes = qa.span_lanes(c.segment(sid), read_judgements(imported), c.gestures(sid))
    kinds = {k.split("/")[0] for k in lanes}
    assert {"consensus"} <= kinds and ("workers" in kinds or "workers_filtered" in kinds)
    seg = c.segment(sid)
    for spans in lanes.values():
        assert all(-1e-6 <= a < b <= seg.duration + 1e-6 for a, b, _ in spans)  # clip seconds


@pytest.mark.slow
def test_rerun_screenshot_headless(annotated, tmp_path):
    if not RERUN.is_file() or not (os.environ.get("DISPLAY") or shutil.which("xvfb-run")):
        pytest.skip("the rerun viewer needs a display or xvfb-run for a screenshot")
    rrd, png = tmp_path / "qa.rrd", tmp_path / "qa.png"
    run(["qa", "annotations", f"corpus={annotated}", f"out={rrd}", "annotations="])
    assert qa.rerun_screenshot(rrd, png, size="800x500")
    assert png.stat().st_size > 10_000
