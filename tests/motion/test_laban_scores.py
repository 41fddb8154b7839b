"""Score IO: LabanEditor JSON and TXT, gestureBot, and what the real files contain."""

import json
from pathlib import Path

import numpy as np
import pytest

from tgt_dataset.errors import InputError, TgtError
from tgt_dataset.motion.laban import LIMBS, STATES
from tgt_dataset.motion.scores import (Score, read_score, score_from_gesturebot, score_from_laban_json,
                                       score_to_gesturebot, score_to_laban_json, write_score)

REAL = Path(__file__).resolve().parents[2].parent / "shared" / "realdata"
LIB = REAL / "robot_library" / "labanotation_library"
needs_lib = pytest.mark.skipif(not LIB.is_dir(), reason=f"robot library not found at {LIB}")


def random_score(rng, k=5, name="g"):
    limbs = rng.integers(0, 26, size=(k, 4))
    return Score.from_states(name, np.sort(rng.choice(5000, k, replace=False)).astype(float), limbs)


def same(a, b, rotation=True):
    np.testing.assert_array_equal(a.times_ms, b.times_ms)
    np.testing.assert_array_equal(a.limbs, b.limbs)
    np.testing.assert_array_equal(a.head, b.head)
    np.testing.assert_array_equal(a.durations, b.durations)
    if rotation:
        np.testing.assert_array_equal(a.rotation_deg, b.rotation_deg)
        assert a.rotation_dir == b.rotation_dir


@needs_lib
def test_reads_all_92_robot_gestures():
    files = sorted(LIB.glob("*.json"))
    assert len(files) == 92
    for f in files:
        s = read_score(f)
        assert s.name == f.stem  # names keep their spaces ("beat rotate", "deictic me l")
        assert len(s) >= 1 and np.all(np.diff(s.times_ms) >= 0)
        assert s.limbs.min() >= 0


@needs_lib
def test_real_file_quirks():
    s = read_score(LIB / "open two arms.json")  # Position2 at -500 ms: sorted by time, not by key
    assert s.times_ms.tolist() == [-500, 1, 500, 1500, 2500, 4500]
    assert s.rotation_deg.tolist()[0] == 45 and s.rotation_dir[0] == "ToRight"
    w = read_score(LIB / "wave happily.json")  # the last keyframe has no start time
    assert len(w) == 11 and w.durations[-1] == -1 and w.times_ms[-1] > 8500
    b = read_score(LIB / "beat rotate.json")
    assert b.durations.tolist() == [0, 0, 0, -1] and b.rotation_deg.tolist() == [0, 30, -30, 0]
    h = read_score(LIB / "happy4.json")
    assert ("Place", "Normal") in [v for kf in h.symbols() for v in kf.values()]


@needs_lib
def test_library_round_trips_through_every_format(tmp_path):
    for f in sorted(LIB.glob("*.json")):
        s = read_score(f)
        for fmt, suffix in (("laban_json", ".json"), ("laban_txt", ".txt"), ("gesturebot", ".gb.json")):
            out = write_score(s, tmp_path / f"{f.stem}{suffix}", fmt)
            back = read_score(out, fmt)
            same(s, back, rotation=fmt != "gesturebot")


def test_json_write_read(tmp_path):
    s = random_score(np.random.default_rng(1), 7, name="my gesture")
    p = write_score(s, tmp_path / "a b.json")
    back = read_score(p)
    assert back.name == "my gesture"
    same(s, back)
    obj = json.loads(p.read_text())
    kf = obj["my gesture"]["Position0"]
    assert list(kf) == ["start time", "duration", "head"] + list(LIMBS) + ["rotation"]
    assert kf["head"] == ["Forward", "Normal"] and kf["rotation"] == ["ToLeft", "0"]
    assert obj["my gesture"]["Position6"]["duration"] == ["-1"]


def test_last_key_named_by_frame():
    s = Score.from_states("x", [67, 826, 5116], np.zeros((3, 4)), frames=[2, 25, 155])
    assert list(score_to_laban_json(s)["x"]) == ["Position0", "Position1", "Position155"]


def test_gesturebot_format():
    s = random_score(np.random.default_rng(2), 3)
    gb = score_to_gesturebot(s)
    assert len(gb) == 4 and gb[-1] == {"time": float(s.times_ms[-1])}
    assert set(gb[0]) == {"time", "head", "relbow", "rwrist", "lelbow", "lwrist"}
    assert set(gb[0]["relbow"]) == {"dur", "dir", "lvl"}
    same(s, score_from_gesturebot(gb, "g"), rotation=False)
    # gestureBot -> LabanEditor -> gestureBot
    again = score_to_gesturebot(score_from_laban_json(score_to_laban_json(score_from_gesturebot(gb, "g"))))
    assert again == gb


@needs_lib
def test_gesturebot_sample_file():
    s = read_score(REAL / "robot_library" / "gesturebot_format.json")
    assert len(s) == 1 and s.times_ms.tolist() == [0.0]
    assert s.symbols()[0]["right wrist"] == ("Forward", "Low")


def test_bad_files_name_file_and_record(tmp_path):
    p = tmp_path / "bad.json"
    p.write_text(json.dumps({"g": {"Position0": {"start time": ["1"], "duration": ["1"],
                                                 "right elbow": ["Up", "High"], "right wrist": ["Place", "Low"],
                                                 "left elbow": ["Place", "Low"], "left wrist": ["Place", "Low"]}}}))
    with pytest.raises(InputError, match=r"bad\.json: record Position0: right elbow: unknown"):
        read_score(p)
    p.write_text("{not json")
    with pytest.raises(InputError, match="not JSON"):
        read_score(p)
    p.write_text(json.dumps({"a": {}, "b": {}}))
    with pytest.raises(InputError, match="one score"):
        read_score(p)
    t = tmp_path / "bad.txt"
    t.write_text("#0\nStart Time:1\nRight Elbow:Place:Low\n")
    with pytest.raises(InputError, match="missing"):
        read_score(t)


def test_txt_reads_crlf_and_labaneditor_layout(tmp_path):
    text = ("#0\r\nStart Time:1\r\nDuration:1\r\nHead:Forward:Normal\r\nRight Elbow:Place:Low\r\n"
            "Right Wrist:Forward:Low\r\nLeft Elbow:Place:Low\r\nLeft Wrist:Forward:Low\r\nRotation:ToLeft:0.0\r\n")
    p = tmp_path / "take.txt"
    p.write_bytes(text.encode())
    s = read_score(p)
    assert s.name == "take" and s.symbols()[0]["right wrist"] == ("Forward", "Low")


def test_write_refuses_overwrite(tmp_path):
    s = random_score(np.random.default_rng(3))
    p = write_score(s, tmp_path / "x.json")
    with pytest.raises(TgtError, match="overwrite=true"):
        write_score(s, p)
    write_score(s, p, overwrite=True)
    assert [q.name for q in tmp_path.iterdir()] == ["x.json"]  # no temporary left behind
    with pytest.raises(TgtError, match="unknown score format"):
        write_score(s, tmp_path / "y.json", "bvh")


def test_states_are_written_as_labaneditor_spells_them():
    s = Score.from_states("x", [1], [[24, 25, 26, 0]])
    kf = score_to_laban_json(s)["x"]["Position0"]
    assert kf["right elbow"] == ["Place", "High"] and kf["right wrist"] == ["Place", "Low"]
    assert kf["left wrist"] == list(STATES[0]) == ["Forward", "High"]
