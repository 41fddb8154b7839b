"""`tgt laban` reads what `tgt ingest` reads, the same way: Kinect CSVs through the one Kinect reader (the
same refusals), BVH through the BVH ingest reader; and a folder it cannot write is a one-line error."""

from __future__ import annotations

import contextlib
import os
import subprocess
from pathlib import Path

import numpy as np
import pytest

from tgt_dataset.errors import InputError, TgtError
from tgt_dataset.motion import stage
from tgt_dataset.motion.laban import state_code
from tgt_dataset.motion.playback import play_score
from tgt_dataset.motion.scores import Score, read_score


def kinect_row(t, value=0.5, state=2):
    return ",".join([str(t)] + [f"{value},{-value},{2 + value},{state}"] * 25) + ","


def held_pose_score():
    """Hands forward-high at 1 s and to the right at 2 s, at rest otherwise."""
    fwd_high, right_normal = state_code("Forward", "High"), state_code("Right", "Normal")
    place_low = state_code("Place", "Low")
    return Score.from_states("t", [0, 1000, 2000, 3000],
                             [[place_low] * 4, [fwd_high, fwd_high, place_low, place_low],
                              [right_normal, right_normal, place_low, place_low], [place_low] * 4])


def assert_held_poses_found(score: Score, truth: Score, tol_ms=200):
    for k in (1, 2):
        t = truth.times_ms[k]
        near = np.flatnonzero(np.abs(score.times_ms - t) <= tol_ms)
        assert any((score.limbs[i] == truth.limbs[k]).all() for i in near), t


# ---- Kinect CSV: one reader, one validation, for ingest and laban --------------------------------------------

@pytest.mark.parametrize("stamps", [[0, 33, 20, 66], [89810293609, 89810634305, 89810634305, 89811300000]],
                         ids=["ms_backwards", "ticks_repeated"])
def test_out_of_order_timestamps_refused_by_laban_and_ingest_alike(tmp_path, stamps):
    from tgt_dataset.ingest.common import IngestParams, Job
    from tgt_dataset.ingest.kinect_source import load_clips

    csv = tmp_path / "take.csv"
    csv.write_text("\n".join(kinect_row(t) for t in stamps) + "\n")
    out = tmp_path / "take.json"
    with pytest.raises(InputError) as by_laban:
        stage.run_laban(csv, out)
    with pytest.raises(InputError) as by_ingest:
        load_clips(Job("kinect", "take", (("file", str(csv)),)), IngestParams("kinect"))
    assert str(by_laban.value) == str(by_ingest.value)
    assert str(by_laban.value) == f"{csv}: record row 3: timestamps must increase (row 3 is not after row 2)"
    assert not out.exists() and list(tmp_path.iterdir()) == [csv]


def test_increasing_timestamps_still_read_by_both(tmp_path):
    from tgt_dataset.ingest.common import IngestParams, Job
    from tgt_dataset.ingest.kinect_source import load_clips

    csv = tmp_path / "take.csv"
    csv.write_text("\n".join(kinect_row(t) for t in (89810293609, 89810634305, 89810967000)) + "\n")
    score, n = stage.run_laban(csv, tmp_path / "take.json")
    assert n == 3 and len(score) >= 1
    [clip] = load_clips(Job("kinect", "take", (("file", str(csv)),)), IngestParams("kinect"))
    assert clip.stats["recorded_frames"] == 3


# ---- BVH: through the BVH ingest reader ---------------------------------------------------------------------

def test_bvh_input_is_read_as_bvh(tmp_path, capsys):
    from tgt_dataset.export.bvh import write_bvh

    truth = held_pose_score()
    _, pos = play_score(truth, times_ms=np.arange(0, 3001, 40.0))  # 25 fps, canonical metres
    bvh = tmp_path / "take.bvh"
    write_bvh(bvh, pos, fps=25.0, scale=100.0)  # centimetres, as most BVH files
    out = tmp_path / "take.json"
    stage.laban_command({"input": str(bvh), "output": str(out)})
    assert capsys.readouterr().out.strip() == f"wrote {out}: {len(read_score(out))} keyframes over 76 frames"
    s = read_score(out)
    assert s.times_ms[-1] == 3000  # the file's own rate: frame i at 40 * i ms
    assert_held_poses_found(s, truth)


def test_bvh_scores_as_its_ingested_corpus(tmp_path, realdata):
    """A real BVH read by laban directly and the corpus `tgt ingest source=bvh` makes of it: the same score."""
    from tgt_dataset.cli import run

    bvh = realdata / "mocap" / "pymo_AV_8Walk_Meredith_HVHA_Rep1.bvh"
    corpus = tmp_path / "corpus"
    run(["ingest", "source=bvh", f"input={bvh}", f"out={corpus}"])
    from tgt_dataset.corpus import read_corpus

    [sid] = read_corpus(corpus).segment_ids
    direct, n = stage.run_laban(bvh, tmp_path / "direct.json")
    via, m = stage.run_laban(corpus, tmp_path / "via.json", segment=sid)
    assert n == m > 100
    np.testing.assert_array_equal(direct.times_ms, via.times_ms)
    np.testing.assert_array_equal(direct.limbs, via.limbs)


def test_a_broken_bvh_gets_the_bvh_readers_message(tmp_path):
    bad = tmp_path / "broken.bvh"
    bad.write_text("HIERARCHY\nROOT Hips\n{\n  OFFSET 0 0 0\n")
    with pytest.raises(InputError) as e:
        stage.run_laban(bad, tmp_path / "x.json")
    assert str(e.value).startswith(str(bad)) and "fields" not in str(e.value)
    bad.write_text("0,1,2\n")
    with pytest.raises(InputError, match="not a BVH file"):
        stage.run_laban(bad, tmp_path / "x.json")
    assert not (tmp_path / "x.json").exists()


def test_a_file_of_another_kind_names_what_laban_reads(tmp_path):
    other = tmp_path / "notes.txt"
    other.write_text("some notes\nabout a take\n")
    with pytest.raises(InputError) as e:
        stage.run_laban(other, tmp_path / "x.json")
    msg = str(e.value)
    assert msg.startswith(f"{other}: ") and "\n" not in msg
    assert "Kinect v2 CSV, a BVH file or a corpus directory" in msg


# ---- an output folder it cannot write -------------------------------------------------------------------------

@contextlib.contextmanager
def read_only_folder(path: Path):
    """A folder nobody may write into (root included: the immutable attribute), restored afterwards."""
    path.mkdir()
    if os.geteuid() == 0:
        r = subprocess.run(["chattr", "+i", str(path)], capture_output=True)
        undo = ["chattr", "-i", str(path)]
        if r.returncode != 0:
            pytest.skip(f"cannot make a read-only folder as root here (chattr: {r.stderr.decode().strip()})")
    else:
        path.chmod(0o555)
        undo = None
    try:
        try:
            (path / ".probe").touch()
        except PermissionError:
            pass
        else:
            (path / ".probe").unlink()
            pytest.skip("this file system lets us write into a read-only folder")
        yield path
    finally:
        if undo:
            subprocess.run(undo, check=True)
        else:
            path.chmod(0o755)


def test_read_only_output_folder_is_a_one_line_error(tmp_path):
    csv = tmp_path / "take.csv"
    csv.write_text("\n".join(kinect_row(t) for t in (0, 33, 66, 99)) + "\n")
    with read_only_folder(tmp_path / "locked") as locked:
        for out in (locked / "take.json", locked / "sub" / "take.json"):
            with pytest.raises(TgtError) as e:
                stage.run_laban(csv, out)
            msg = str(e.value)
            assert "\n" not in msg and str(locked) in msg and "not writable" in msg, msg
            assert not isinstance(e.value, PermissionError)
        assert list(locked.iterdir()) == []
