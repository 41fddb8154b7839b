"""Ctrl-C (SIGINT to the process group, as a terminal sends it) and SIGTERM, with a worker pool: the command
exits within seconds, stops every worker and leaves no temporary folder (issue 14, item 3). Real signals, real
processes."""

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import psutil
import pytest

from tests.ingest.conftest import body25_person

EXIT_WITHIN_S = 10.0


@pytest.fixture(scope="module")
def openpose_videos(tmp_path_factory):
    """16 videos x 1500 frames of OpenPose JSON: long enough that ingest with 2 workers runs for seconds even
    with the fast reader (about 6,000-13,000 frames/s here)."""
    root = tmp_path_factory.mktemp("op")
    rng = np.random.default_rng(0)
    person = body25_person(rng)
    for v in range(16):
        d = root / f"talk{v}"
        d.mkdir()
        for t in range(1500):
            p = person.copy()
            p[:, :2] += rng.normal(0, 2.0, size=(25, 2))
            (d / f"talk{v}_{t:012d}_keypoints.json").write_text(json.dumps(
                {"version": 1.3, "people": [{"person_id": [-1], "pose_keypoints_2d": p.ravel().round(2).tolist()}]}))
    return root


def _sigint_as_in_a_terminal():
    """The command gets Ctrl-C's default disposition even when the suite itself was started with SIGINT ignored
    (a background job of a script, `nohup`): a process that inherits SIG_IGN rightly keeps ignoring it."""
    signal.signal(signal.SIGINT, signal.SIG_DFL)


def _start(args, cwd):
    return subprocess.Popen([sys.executable, "-m", "tgt_dataset.cli", *args], cwd=cwd, stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, start_new_session=True,
                            preexec_fn=_sigint_as_in_a_terminal)


def _wait_for_workers(proc, n, timeout=60.0):
    """The pool's processes, once `n` are running (so the signal lands mid-work)."""
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        if proc.poll() is not None:
            pytest.fail(f"finished before it could be interrupted: {proc.communicate()[1][-500:]}")
        kids = psutil.Process(proc.pid).children(recursive=True)
        if len(kids) >= n:
            return kids
        time.sleep(0.05)
    pytest.fail("the worker pool never started")


@pytest.mark.parametrize("sig,to_group,code,again", [
    (signal.SIGINT, True, 130, None),    # Ctrl-C in a terminal: the whole foreground process group
    (signal.SIGINT, True, 130, 0.05),    # Ctrl-C pressed twice: the second lands in the clean-up
    (signal.SIGTERM, False, 143, None),  # `kill PID`, a scheduler's stop
    (signal.SIGTERM, True, 143, None),   # `kill -- -PGID`
])
def test_ingest_with_workers_stops_cleanly(openpose_videos, tmp_path, sig, to_group, code, again):
    out = tmp_path / "corpus"
    proc = _start(["ingest", "source=openpose", f"input={openpose_videos}", f"out={out}", "workers=2",
                   f"work={tmp_path}/w"], cwd=tmp_path)
    kids = _wait_for_workers(proc, 2)
    time.sleep(0.2)
    assert proc.poll() is None, "ingest finished before the signal: the test data is too small for this machine"
    t0 = time.monotonic()
    os.killpg(proc.pid, sig) if to_group else os.kill(proc.pid, sig)
    if again:
        time.sleep(again)
        os.killpg(proc.pid, sig)
    try:
        _, err = proc.communicate(timeout=EXIT_WITHIN_S)
    except subprocess.TimeoutExpired:
        os.killpg(proc.pid, signal.SIGKILL)
        pytest.fail(f"still running {EXIT_WITHIN_S} s after the signal (hung)")
    assert proc.returncode == code, err[-800:]
    assert time.monotonic() - t0 < EXIT_WITHIN_S
    assert "Traceback" not in err, err[-1500:]
    _, alive = psutil.wait_procs(kids, timeout=2.0)
    assert alive == [], f"worker processes left running: {[p.pid for p in alive]}"
    assert sorted(p.name for p in tmp_path.iterdir()) == [], "a temporary or partial artifact was left"


@pytest.mark.parametrize("sig,to_group,code", [(signal.SIGINT, True, 130), (signal.SIGTERM, False, 143)])
def test_synth_with_spawned_workers_stops_cleanly(tmp_path, sig, to_group, code):
    proc = _start(["synth", f"out={tmp_path}/synth", "talks=8", "workers=2", "seed=3", f"work={tmp_path}/w"],
                  cwd=tmp_path)
    kids = _wait_for_workers(proc, 2)
    time.sleep(1.0)
    os.killpg(proc.pid, sig) if to_group else os.kill(proc.pid, sig)
    try:
        _, err = proc.communicate(timeout=EXIT_WITHIN_S)
    except subprocess.TimeoutExpired:
        os.killpg(proc.pid, signal.SIGKILL)
        pytest.fail("synth hung after the signal")
    assert proc.returncode == code, err[-800:]
    assert "Traceback" not in err, err[-1500:]
    _, alive = psutil.wait_procs(kids, timeout=2.0)
    assert alive == []
    assert [p.name for p in Path(tmp_path).iterdir()] == []
