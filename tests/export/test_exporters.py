import shutil

import numpy as np
import pytest

from tgt_dataset.export.bvh import bvh_forward_kinematics, positions_to_rotations, rest_offsets, write_bvh
from tgt_dataset.export.kinect_csv import kinect_csv_text
from tgt_dataset.export.video import write_stick_video
from tgt_dataset.skeletons import CANONICAL


def gesture(n=40):
    """A rigid-bone upper body waving its right forearm (bone lengths constant)."""
    off = {"spine": (0, .25, 0), "neck": (0, .25, 0), "head": (0, .2, 0), "nose": (0, .1, .08),
           "l_shoulder": (.18, -.03, 0), "l_elbow": (0, -.28, 0), "l_wrist": (0, -.25, 0),
           "r_shoulder": (-.18, -.03, 0), "r_elbow": (0, -.28, .0), "r_wrist": (0, -.25, 0),
           "l_hip": (.1, -.05, 0), "r_hip": (-.1, -.05, 0)}
    p = np.zeros((n, 13, 3))
    for j in range(1, 13):
        name = CANONICAL.joint_names[j]
        p[:, j] = p[:, CANONICAL.parents[j]] + np.asarray(off[name])
    ang = np.linspace(0, 2.0, n)
    re, rw = CANONICAL.index("r_elbow"), CANONICAL.index("r_wrist")
    p[:, rw] = p[:, re] + 0.25 * np.stack([-np.sin(ang), -np.cos(ang) * 0.6, np.cos(ang) * 0.8], 1) / \
        np.linalg.norm(np.stack([-np.sin(ang), -np.cos(ang) * 0.6, np.cos(ang) * 0.8], 1), axis=1, keepdims=True)
    return p


def test_bvh_rotations_reproduce_positions():
    p = gesture()
    off = rest_offsets(p)
    local = positions_to_rotations(p, off)
    back = bvh_forward_kinematics(off, p[:, 0], local)
    # Directions of multi-child joints are a best fit; the arm chain is exact.
    for j in ("r_wrist", "r_elbow", "l_wrist", "head"):
        i = CANONICAL.index(j)
        assert np.abs(back[:, i] - p[:, i]).max() < 0.02, j


def test_bvh_loads_with_a_standard_reader(tmp_path):
    bvhio = pytest.importorskip("bvhio")
    p = gesture()
    f = tmp_path / "g.bvh"
    write_bvh(f, p, fps=25)
    root = bvhio.readAsHierarchy(str(f))
    names = [j.Name for j, _, _ in root.layout()]
    assert names[0] == "pelvis" and set(CANONICAL.joint_names) <= set(names)
    bvh = bvhio.readAsBvh(str(f))
    assert bvh.FrameCount == 40 and abs(bvh.FrameTime - 0.04) < 1e-6
    # the standard reader's forward kinematics puts the right wrist where we had it (cm)
    last = root.loadPose(39)
    wrist = next(j for j, _, _ in last.layout() if j.Name == "r_wrist")
    pos = np.array(wrist.PositionWorld)
    assert np.abs(pos / 100.0 - p[39, CANONICAL.index("r_wrist")]).max() < 0.02


def test_kinect_csv_layout():
    p = gesture(5)
    filled = np.zeros((5, 13), bool)
    filled[2, CANONICAL.index("l_wrist")] = True
    text = kinect_csv_text(p, fps=30, filled=filled)
    rows = text.strip().splitlines()
    assert len(rows) == 5
    fields = rows[2].split(",")
    assert len(fields) == 102 and fields[-1] == ""  # timestamp + 25 × 4 + trailing comma
    assert float(rows[1].split(",")[0]) == pytest.approx(33.333, abs=1e-3)
    wrist_l_state = fields[1 + 6 * 4 + 3]  # Kinect index 6 = wristL
    assert wrist_l_state == "1"


@pytest.mark.skipif(shutil.which("ffmpeg") is None, reason="ffmpeg is not installed")
def test_stick_video_with_audio(tmp_path):
    import subprocess

    import soundfile as sf

    sr = 16000
    sf.write(tmp_path / "a.wav", (0.1 * np.sin(np.arange(sr * 2) / sr * 2 * np.pi * 220)).astype(np.float32), sr)
    out = write_stick_video(tmp_path / "v.mp4", gesture(50), 25, wav=tmp_path / "a.wav",
                            types=["Beat"] * 25 + ["Imagistic"] * 25)
    probe = subprocess.run(["ffprobe", "-v", "error", "-show_entries", "stream=codec_type", "-of", "csv=p=0",
                            str(out)], capture_output=True, text=True)
    assert sorted(probe.stdout.split()) == ["audio", "video"]
