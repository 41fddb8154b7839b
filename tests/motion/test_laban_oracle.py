"""Our converter against the scores Microsoft's LabanEditor made of its own Kinect captures."""

import json
from pathlib import Path

import numpy as np
import pytest

from tgt_dataset.ingest.kinect import read_kinect_csv
from tgt_dataset.motion.keyframes import fill_gaps
from tgt_dataset.motion.laban import KINECT_JOINTS, LIMBS
from tgt_dataset.motion.scores import read_score
from tgt_dataset.motion.stage import laban_command, laban_score

REAL = Path(__file__).resolve().parents[2].parent / "shared" / "realdata"
KL = REAL / "kinect_laban"
CAPTURES = ["Ges01_wavehand", "Ges02_balancinghands", "Ges03_drawlines"]
pytestmark = pytest.mark.skipif(not KL.is_dir(), reason=f"real samples not found at {KL}")


def ours(name, algorithm):
    cap = read_kinect_csv(KL / "captures" / f"{name}.csv", dtype=np.float64)
    times, positions, _ = fill_gaps(cap.timestamps_ms, cap.positions)
    return laban_score(times, positions, KINECT_JOINTS, name, algorithm)


@pytest.mark.parametrize("name", CAPTURES)
def test_total_matches_labaneditor(name):
    theirs = read_score(KL / "scores" / f"{name}.total.json")
    mine = ours(name, "total")
    assert mine.times_ms.tolist() == theirs.times_ms.tolist()  # exact, not just within a frame
    np.testing.assert_array_equal(mine.limbs, theirs.limbs)
    np.testing.assert_array_equal(mine.head, theirs.head)
    assert set(theirs.rotation_dir) == {"ToLeft"} and not theirs.rotation_deg.any()
    assert theirs.durations[-1] == -1


@pytest.mark.parametrize("name", CAPTURES)
def test_naive_matches_labaneditor_every_frame(name):
    theirs = read_score(KL / "scores" / f"{name}.naive.json")
    mine = ours(name, "naive")
    assert len(mine) == len(theirs)  # gap filling adds the same frames
    np.testing.assert_array_equal(mine.times_ms, theirs.times_ms)  # 1 + 33 * index
    np.testing.assert_array_equal(mine.limbs, theirs.limbs)


def test_frame_counts_after_gap_filling():
    for name, n_rows, n_frames in zip(CAPTURES, (154, 161, 213), (156, 163, 218)):
        cap = read_kinect_csv(KL / "captures" / f"{name}.csv")
        assert cap.n_frames == n_rows
        assert fill_gaps(cap.timestamps_ms, cap.positions)[0].shape[0] == n_frames


def test_other_labaneditor_scores_parse():
    s = read_score(KL / "scores" / "joints_right_arm_up_down.total.json")
    assert s.name == "joints -Right Arm Up&Down" and len(s) == 6
    assert s.times_ms.tolist() == [67, 364, 1024, 1255, 1585, 2377]
    assert s.symbols()[2]["right wrist"] == ("Forward", "High")
    g = read_score(KL / "scores" / "generated_motion_sample.json")
    assert len(g) == 17 and np.all(np.diff(g.times_ms) > 0)
    for name in CAPTURES:
        p = read_score(KL / "scores" / f"{name}.parallel.json")
        assert len(p) >= 10 and set(LIMBS) == set(p.symbols()[0])


@pytest.mark.parametrize("algorithm", ["total", "naive"])
def test_command_reproduces_file(tmp_path, capsys, algorithm):
    out = tmp_path / f"Ges02_balancinghands.{algorithm}.json"
    laban_command({"input": str(KL / "captures" / "Ges02_balancinghands.csv"), "output": str(out),
                   "algorithm": algorithm, "segment": None, "window": 31, "sigma": 5, "body_frame": "per_frame",
                   "format": "laban_json", "overwrite": False, "work": str(tmp_path)})
    line = capsys.readouterr().out.strip()
    theirs = json.loads((KL / "scores" / f"Ges02_balancinghands.{algorithm}.json").read_text())
    mine = json.loads(out.read_text())
    (tk, tv), = theirs.items()
    (mk, mv), = mine.items()
    assert list(tv) == list(mv)  # the same Position keys, including "Position162" for the last frame
    for key in tv:
        assert float(tv[key]["start time"][0]) == float(mv[key]["start time"][0])
        for field in ("head", "rotation") + LIMBS:
            assert tv[key][field] == mv[key][field], (key, field)
    n = len(mv)
    assert line == f"wrote {out}: {n} keyframes over 163 frames"


@pytest.mark.parametrize("name", CAPTURES)
def test_float32_positions_give_the_same_score(name):
    cap = read_kinect_csv(KL / "captures" / f"{name}.csv")  # the default float32 reading
    times, positions, _ = fill_gaps(cap.timestamps_ms, cap.positions)
    s = laban_score(times, positions, KINECT_JOINTS, name)
    theirs = read_score(KL / "scores" / f"{name}.total.json")
    assert s.times_ms.tolist() == theirs.times_ms.tolist()
    np.testing.assert_array_equal(s.limbs, theirs.limbs)
