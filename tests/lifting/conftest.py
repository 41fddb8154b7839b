"""Fixtures for the lifting tests: smooth random gesturing on the canonical skeleton, and small corpora."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from tgt_dataset.skeletons import CANONICAL

REALDATA = Path(__file__).resolve().parents[2].parent / "shared" / "realdata"
J = CANONICAL.index
TINY = dict(hidden=64, steps_per_epoch=60, max_epochs=4, patience=2, val_poses=300, stat_poses=2000)


@pytest.fixture(scope="session", autouse=True)
def one_thread():
    """Tiny networks on a shared 2-core machine run several times faster on one thread."""
    import torch
    n = torch.get_num_threads()
    torch.set_num_threads(1)
    yield
    torch.set_num_threads(n)


def _smooth_noise(rng, t: int, fps: float, n: int, period_s=(1.0, 4.0)) -> np.ndarray:
    """(t, n) sums of three sinusoids with random periods and phases, in [-1, 1] roughly."""
    time = np.arange(t) / fps
    out = np.zeros((t, n))
    for _ in range(3):
        per = rng.uniform(*period_s, size=n)
        out += np.sin(2 * np.pi * time[:, None] / per + rng.uniform(0, 2 * np.pi, size=n)) / 3
    return out


def gesture_motion(seconds: float = 4.0, fps: float = 25.0, seed: int = 0, size: float = 1.0) -> np.ndarray:
    """(T, 13, 3) root-relative canonical motion in project axes: a standing speaker facing +z who sways a
    little and moves both arms smoothly (upper arm swing, elbow flexion), scaled by `size`."""
    rng = np.random.default_rng(seed)
    t = int(round(seconds * fps))
    s = _smooth_noise(rng, t, fps, 9)
    base = {"pelvis": (0, 0, 0), "spine": (0, 0.25, 0.0), "neck": (0, 0.5, 0.0), "head": (0, 0.66, 0.02),
            "nose": (0, 0.65, 0.11), "l_shoulder": (0.18, 0.47, 0), "r_shoulder": (-0.18, 0.47, 0),
            "l_hip": (0.1, -0.03, 0), "r_hip": (-0.1, -0.03, 0)}
    pos = np.zeros((t, 13, 3))
    for n, v in base.items():
        pos[:, J(n)] = v
    for side, sign, k in (("l", 1.0, 0), ("r", -1.0, 3)):
        elev = 0.9 + 0.7 * s[:, k]  # upper arm angle from hanging down
        azim = 0.7 + 0.7 * s[:, k + 1]  # 0 sideways, pi/2 forward
        flex = 1.2 + 0.8 * s[:, k + 2]  # elbow
        up = np.stack([sign * np.sin(elev) * np.cos(azim), -np.cos(elev), np.sin(elev) * np.sin(azim)], -1)
        bend = np.array([0.0, 0.6, 1.0]) - (up @ np.array([0.0, 0.6, 1.0]))[:, None] * up
        bend /= np.linalg.norm(bend, axis=-1, keepdims=True)
        fore = np.cos(flex)[:, None] * up + np.sin(flex)[:, None] * bend
        sh = pos[:, J(f"{side}_shoulder")]
        pos[:, J(f"{side}_elbow")] = sh + 0.28 * up
        pos[:, J(f"{side}_wrist")] = sh + 0.28 * up + 0.25 * fore
    yaw, lean = 0.25 * s[:, 6], 0.08 * s[:, 7]
    c, sn = np.cos(yaw), np.sin(yaw)
    upper = [J(n) for n in CANONICAL.joint_names if n not in ("pelvis", "l_hip", "r_hip")]
    x, z = pos[:, upper, 0].copy(), pos[:, upper, 2].copy()
    pos[:, upper, 0], pos[:, upper, 2] = c[:, None] * x + sn[:, None] * z, -sn[:, None] * x + c[:, None] * z
    pos[:, upper, 2] += lean[:, None] * pos[:, upper, 1]
    return (pos * size).astype(np.float32)


def write_motion_corpus(path, n_speakers: int = 3, seconds: float = 4.0, fps: float = 25.0, seed: int = 0,
                        with_2d: bool = False):
    """A corpus artifact with a canonical 3D stream per segment (one segment per speaker), optionally with a
    detector-like BODY_25 2D stream seen by a frontal camera."""
    from tgt_dataset.artifacts import artifact_writer
    from tgt_dataset.corpus import CorpusData, write_corpus
    from tgt_dataset.records import PoseSequence, Segment

    segs, poses = [], {}
    for i in range(n_speakers):
        sid = f"talk{i}_0"
        pos = gesture_motion(seconds, fps, seed * 100 + i, size=0.9 + 0.1 * i)
        segs.append(Segment(sid, f"talk{i}", f"spk{i}", 0.0, len(pos) / fps))
        streams = {"3d": PoseSequence(pos, fps, "canonical", "root_rel_m")}
        if with_2d:
            uv, conf = body25_view(pos, seed=seed * 100 + i)
            streams["2d"] = PoseSequence(uv, fps, "openpose_body25", "image_px", confidence=conf)
        poses[sid] = streams
    with artifact_writer(path, "test_motion") as w:
        write_corpus(w, CorpusData(segs, poses, []))
    return Path(path)


def body25_view(pos: np.ndarray, seed: int = 0, distance: float = 3.0, focal: float = 1500.0,
                legs_conf: float = 0.9):
    """Project canonical 3D through a fixed frontal camera into BODY_25 pixels + confidence (ears placed
    beside the head, legs and feet missing)."""
    from tgt_dataset.lifting.cameras import intrinsics, look_at, project
    from tgt_dataset.skeletons import get_skeleton

    b25 = get_skeleton("openpose_body25")
    t = len(pos)
    eye = np.array([0.0, 0.5, distance])
    r, tt = look_at(eye, np.array([0.0, 0.4, 0.0]))
    k = intrinsics(focal)
    pts = np.full((t, 25, 3), np.nan)
    for canon, name in (("pelvis", "MidHip"), ("neck", "Neck"), ("nose", "Nose"), ("l_shoulder", "LShoulder"),
                        ("l_elbow", "LElbow"), ("l_wrist", "LWrist"), ("r_shoulder", "RShoulder"),
                        ("r_elbow", "RElbow"), ("r_wrist", "RWrist"), ("l_hip", "LHip"), ("r_hip", "RHip")):
        pts[:, b25.index(name)] = pos[:, J(canon)]
    across = pos[:, J("l_shoulder")] - pos[:, J("r_shoulder")]
    across /= np.linalg.norm(across, axis=-1, keepdims=True)
    pts[:, b25.index("LEar")] = pos[:, J("head")] + 0.07 * across
    pts[:, b25.index("REar")] = pos[:, J("head")] - 0.07 * across
    uv, _ = project(pts, np.broadcast_to(r, (t, 3, 3)), np.broadcast_to(tt, (t, 3)),
                    np.broadcast_to(k, (t, 3, 3)))
    rng = np.random.default_rng(seed)
    uv = uv + rng.normal(0, 1.0, uv.shape)
    conf = np.where(np.isnan(uv).any(-1), 0.0, 0.85)
    conf[:, [b25.index("MidHip"), b25.index("LHip"), b25.index("RHip")]] = legs_conf
    return uv.astype(np.float32), conf.astype(np.float32)


@pytest.fixture(scope="session")
def motion_corpus(tmp_path_factory) -> Path:
    return write_motion_corpus(tmp_path_factory.mktemp("lift") / "motion", n_speakers=3, seconds=6.0)


@pytest.fixture(scope="session")
def corpus_2d(tmp_path_factory) -> Path:
    return write_motion_corpus(tmp_path_factory.mktemp("lift") / "corpus2d", n_speakers=2, seconds=4.0, seed=5,
                               with_2d=True)


@pytest.fixture(scope="session")
def tiny_lifter(motion_corpus):
    """A small lifter really trained on the motion corpus (a few seconds)."""
    from tgt_dataset.lifting.data import read_motion_corpus, split_clips
    from tgt_dataset.lifting.train import TrainParams, train_lifter

    train, val = split_clips(read_motion_corpus(motion_corpus), 0.3, 0)
    lifter, history = train_lifter(train, val, TrainParams(**TINY), progress=False)
    return lifter, history


@pytest.fixture
def realdata() -> Path:
    if not REALDATA.is_dir():
        pytest.skip(f"../shared/realdata is absent ({REALDATA}): real-motion tests need it")
    return REALDATA
