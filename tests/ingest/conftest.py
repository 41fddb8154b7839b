import json
from pathlib import Path

import numpy as np
import pytest

REALDATA = Path(__file__).resolve().parents[2].parent / "shared" / "realdata"


@pytest.fixture
def real() -> Path:
    if not REALDATA.is_dir():
        pytest.skip(f"../shared/realdata is absent ({REALDATA}): real-sample tests need it")
    return REALDATA


def body25_person(rng, center=(640.0, 360.0), scale=1.0, conf=0.8, missing=()):
    """A plausible frontal BODY_25 person: (25, 3) x, y, c with 0, 0, 0 for `missing` joints."""
    cx, cy = center
    base = {  # offsets in px at scale 1 (image y down; the speaker's right shoulder is on the image left)
        "Nose": (0, -120), "Neck": (0, -60), "RShoulder": (-80, -55), "RElbow": (-110, 30), "RWrist": (-100, 110),
        "LShoulder": (80, -55), "LElbow": (110, 30), "LWrist": (100, 110), "MidHip": (0, 150), "RHip": (-40, 150),
        "RKnee": (-45, 300), "RAnkle": (-45, 440), "LHip": (40, 150), "LKnee": (45, 300), "LAnkle": (45, 440),
        "REye": (-15, -135), "LEye": (15, -135), "REar": (-35, -125), "LEar": (35, -125), "LBigToe": (55, 460),
        "LSmallToe": (65, 455), "LHeel": (40, 450), "RBigToe": (-55, 460), "RSmallToe": (-65, 455), "RHeel": (-40, 450),
    }
    from tgt_dataset.skeletons import get_skeleton

    names = get_skeleton("openpose_body25").joint_names
    out = np.zeros((25, 3))
    for i, n in enumerate(names):
        dx, dy = base[n]
        out[i] = (cx + scale * dx + rng.normal(0, 0.5), cy + scale * dy + rng.normal(0, 0.5), conf)
        if n in missing:
            out[i] = 0.0
    return out


def write_frames(folder: Path, frames: list[list[np.ndarray]], name="vid", face=False, hands=False):
    """Write OpenPose 1.3 JSON, one file per frame; frames[t] = list of (J, 3) arrays (one per person)."""
    folder.mkdir(parents=True, exist_ok=True)
    for t, people in enumerate(frames):
        ps = []
        for p in people:
            d = {"person_id": [-1], "pose_keypoints_2d": [float(v) for v in p.ravel()]}
            if face:
                d["face_keypoints_2d"] = [1.0, 2.0, 0.5] * 70
            if hands:
                d["hand_left_keypoints_2d"] = [3.0, 4.0, 0.5] * 21
                d["hand_right_keypoints_2d"] = [0.0, 0.0, 0.0] * 21
            ps.append(d)
        (folder / f"{name}_{t:012d}_keypoints.json").write_text(json.dumps({"version": 1.3, "people": ps}))
    return folder
