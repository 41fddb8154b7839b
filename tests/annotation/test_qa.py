"""`tgt qa annotations`: the rerun recording, and the screenshot (rerun's own under a display, else the
matplotlib timeline)."""

from __future__ import annotations

import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

import annotation.qa as qa
from tgt_dataset.cli import run
from tgt_dataset.errors import TgtError
from tests.processes import children_listening, kill_tree, listening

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
    from annotation.judgements import read_judgements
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


# ---- spawn=true: the viewer is local, the .rrd holds the data, the venv need not be on PATH ----------------------

TGT = Path(sys.executable).with_name("tgt")
VIEWER_LINE = re.compile(r"opened the rerun viewer \(pid (\d+)\) on (\S+):(\d+)")


@pytest.fixture(scope="module")
def xdisplay():
    """A virtual X display for the viewer's window (Xvfb), or a skip saying why there is none."""
    import select

    xvfb = shutil.which("Xvfb")
    if not xvfb:
        pytest.skip("Xvfb is not installed: the viewer window needs a display")
    r, w = os.pipe()
    proc = subprocess.Popen([xvfb, "-displayfd", str(w), "-nolisten", "tcp", "-screen", "0", "1280x800x24"],
                            pass_fds=(w,), stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    os.close(w)
    got = b""
    while not got.endswith(b"\n") and select.select([r], [], [], 30)[0]:  # the number, then a newline
        chunk = os.read(r, 32)
        if not chunk:
            break
        got += chunk
    try:
        if not got.strip().isdigit() or proc.poll() is not None:
            pytest.skip("Xvfb did not start")
        yield f":{got.decode().strip()}"
    finally:
        proc.terminate()
        proc.wait(timeout=10)
        os.close(r)  # open until Xvfb is gone: it fails when it cannot write to the pipe


def check_rrd_holds_the_segment(rrd: Path) -> None:
    text = entities(rrd)
    for part in ("/timeline/words", "/timeline/consensus/", "/video/skeleton", "/skeleton3d/joints", "/log"):
        assert part in text, f"{part} missing from {rrd}"


def test_spawn_writes_the_data_and_the_viewer_listens_on_loopback(annotated, imported, tmp_path, xdisplay,
                                                                    monkeypatch, capsys):
    monkeypatch.setenv("DISPLAY", xdisplay)
    rrd = tmp_path / "qa.rrd"
    try:
        run(["qa", "annotations", f"corpus={annotated}", f"annotations={imported}", f"out={rrd}", "spawn=true"])
    except qa.ViewerStartError as e:
        pytest.skip(f"the rerun viewer cannot start here: {e}")
    out = capsys.readouterr().out
    m = VIEWER_LINE.search(out)
    assert m, out
    pid, port = int(m.group(1)), int(m.group(3))
    try:
        check_rrd_holds_the_segment(rrd)  # the whole recording is on disk, not only what preceded the spawn
        assert m.group(2) == "127.0.0.1"
        socks = listening(pid)
        assert ("127.0.0.1", port) in socks and {ip for ip, _ in socks} == {"127.0.0.1"}, socks
    finally:
        kill_tree(pid)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["qa.rrd"]


def test_spawn_with_the_venv_off_path(annotated, tmp_path, xdisplay):
    """The viewer is found beside the SDK / this Python, not only on PATH."""
    rrd = tmp_path / "qa.rrd"
    env = {k: v for k, v in os.environ.items() if k not in ("VIRTUAL_ENV",)}
    env.update(PATH="/usr/bin:/bin", DISPLAY=xdisplay)
    r = subprocess.run([str(TGT), "qa", "annotations", f"corpus={annotated}", f"out={rrd}", "annotations=",
                        "spawn=true"], capture_output=True, text=True, timeout=180, env=env)
    m = VIEWER_LINE.search(r.stdout)
    try:
        if r.returncode != 0 and "viewer exited" in r.stderr:
            pytest.skip(f"the rerun viewer cannot start here: {r.stderr.strip()}")
        assert r.returncode == 0 and "Traceback" not in r.stderr, r.stderr
        assert m and m.group(2) == "127.0.0.1", r.stdout
        check_rrd_holds_the_segment(rrd)
    finally:
        if m:
            kill_tree(int(m.group(1)))
    assert sorted(p.name for p in tmp_path.iterdir()) == ["qa.rrd"]  # no .tmp left


def test_no_viewer_anywhere_is_one_line_and_writes_nothing(annotated, tmp_path, monkeypatch):
    import tgt_dataset.qa.viewer as viewer

    empty = tmp_path / "empty_bin"
    empty.mkdir()
    monkeypatch.setattr(viewer, "_bundled_viewer", lambda: None)
    monkeypatch.setattr(sys, "executable", str(empty / "python"))
    monkeypatch.setenv("PATH", str(empty))
    monkeypatch.setenv("DISPLAY", ":0")
    out = tmp_path / "qa" / "qa.rrd"
    with pytest.raises(TgtError) as e:
        run(["qa", "annotations", f"corpus={annotated}", f"out={out}", "annotations=", "spawn=true"])
    msg = str(e.value)
    assert "\n" not in msg and "rerun viewer executable was not found" in msg and str(empty) in msg
    assert not out.parent.exists() or not any(out.parent.iterdir())


def test_spawn_without_a_display_says_so_and_writes_nothing(annotated, tmp_path, monkeypatch):
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    out = tmp_path / "qa.rrd"
    with pytest.raises(TgtError, match="no display here"):
        run(["qa", "annotations", f"corpus={annotated}", f"out={out}", "annotations=", "spawn=true"])
    assert list(tmp_path.iterdir()) == []
    with pytest.raises(TgtError, match="bind='anywhere' is not an IP address"):
        run(["qa", "annotations", f"corpus={annotated}", f"out={out}", "annotations=", "bind=anywhere"])


@pytest.mark.slow
def test_screenshot_viewer_listens_on_loopback(annotated, tmp_path):
    """The viewer a screenshot runs serves gRPC while it renders: its sockets, watched while it runs."""
    if not RERUN.is_file() or not (os.environ.get("DISPLAY") or shutil.which("xvfb-run")):
        pytest.skip("the rerun viewer needs a display or xvfb-run for a screenshot")
    rrd, png = tmp_path / "qa.rrd", tmp_path / "qa.png"
    run(["qa", "annotations", f"corpus={annotated}", f"out={rrd}", "annotations="])
    with children_listening() as seen:
        ok = qa.rerun_screenshot(rrd, png, size="800x500")
    if not ok:
        pytest.skip("the rerun viewer could not take a screenshot here")
    assert seen and {ip for ip, _ in seen} == {"127.0.0.1"}, seen
