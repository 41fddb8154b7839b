"""What OpenPose would report for a talk: BODY_25 keypoints with jitter, slow bias, motion blur on the wrists,
confidences, dropped joints, frames without the speaker, left/right swaps and occasional extra people
(audience heads at the bottom of the frame, a second person at the edge). Written as OpenPose 1.3 JSON."""

from __future__ import annotations

import json
from dataclasses import dataclass

import numpy as np

from ..skeletons import get_skeleton
from .config import DetectorConfig
from .motion import smooth_noise

BODY25 = get_skeleton("openpose_body25")
_N = BODY25.joint_names
# per joint: (confidence when clearly visible, noise factor)
_PROFILE = {
    "Nose": (0.92, 0.6), "Neck": (0.86, 0.8), "RShoulder": (0.82, 1.0), "LShoulder": (0.82, 1.0),
    "RElbow": (0.74, 1.3), "LElbow": (0.74, 1.3), "RWrist": (0.66, 1.8), "LWrist": (0.66, 1.8),
    "MidHip": (0.55, 2.0), "RHip": (0.5, 2.0), "LHip": (0.5, 2.0), "RKnee": (0.3, 2.5), "LKnee": (0.3, 2.5),
    "RAnkle": (0.18, 3.0), "LAnkle": (0.18, 3.0), "REye": (0.9, 0.5), "LEye": (0.9, 0.5),
    "REar": (0.75, 0.7), "LEar": (0.75, 0.7), "LBigToe": (0.12, 3.0), "LSmallToe": (0.1, 3.0),
    "LHeel": (0.12, 3.0), "RBigToe": (0.12, 3.0), "RSmallToe": (0.1, 3.0), "RHeel": (0.12, 3.0),
}
BASE_CONF = np.array([_PROFILE[n][0] for n in _N])
NOISE_FACTOR = np.array([_PROFILE[n][1] for n in _N])
_I = BODY25.index
ARM_SWAP = [(_I("RElbow"), _I("LElbow")), (_I("RWrist"), _I("LWrist"))]
FULL_SWAP = ARM_SWAP + [(_I("RShoulder"), _I("LShoulder")), (_I("REar"), _I("LEar")), (_I("REye"), _I("LEye")),
                        (_I("RHip"), _I("LHip"))]
DROPPABLE = [_I(n) for n in ("RElbow", "LElbow", "RWrist", "LWrist", "RHip", "LHip", "MidHip", "REar", "LEar")]
HEAD_JOINTS = [_I(n) for n in ("Nose", "Neck", "REye", "LEye", "REar", "LEar", "RShoulder", "LShoulder")]


@dataclass
class Detections:
    speaker: np.ndarray  # (T, 25, 3) x, y, c of the speaker as detected (0, 0, 0 where missing)
    people: list[list[np.ndarray]]  # per frame, every detected person's (25, 3), in output order
    speaker_slot: np.ndarray  # (T,) index of the speaker in people[t], -1 when not detected
    swapped: np.ndarray  # (T,) bool: left/right labels of the speaker were swapped in this frame


def _bursts(rng, n: int, p_start: float, mean_len: float) -> np.ndarray:
    """(n,) bool: Markov bursts starting with probability p_start per frame, geometric lengths."""
    out = np.zeros(n, bool)
    starts = np.flatnonzero(rng.random(n) < p_start)
    lens = rng.geometric(1.0 / mean_len, len(starts))
    for s, L in zip(starts, lens):
        out[s:s + L] = True
    return out


def detect(rng, clean: np.ndarray, depth: np.ndarray, head_depth: np.ndarray, wrist_speed: np.ndarray,
           width: int, height: int, shoulder_px: float, fps: float, cfg: DetectorConfig) -> Detections:
    """clean: (T, 25, 2) noise-free pixels; depth (T, 25) metres; head_depth (T,) depth of the head centre;
    wrist_speed (T, 2) left, right wrist speed in m/s."""
    T = clean.shape[0]
    sd = cfg.jitter * shoulder_px * NOISE_FACTOR
    xy = clean + rng.normal(0.0, 1.0, clean.shape) * sd[None, :, None]
    bias = smooth_noise(rng, T, 0.5 * fps, 1.0, dims=50).reshape(T, 25, 2)
    xy += bias * (cfg.bias * shoulder_px * NOISE_FACTOR)[None, :, None]
    for k, name in enumerate(("LWrist", "RWrist")):
        j = _I(name)
        xy[:, j] += rng.normal(0.0, 1.0, (T, 2)) * (cfg.blur * shoulder_px * wrist_speed[:, k])[:, None]
    conf = BASE_CONF[None, :] + smooth_noise(rng, T, 0.3 * fps, 0.05, dims=25) + rng.normal(0.0, 0.03, (T, 25))
    for k, name in enumerate(("LWrist", "RWrist", "LElbow", "RElbow")):
        conf[:, _I(name)] -= 0.1 * wrist_speed[:, k % 2] * (1.0 if "Wrist" in name else 0.5)
    for name in ("REar", "LEar"):  # the ear turned away is hardly seen
        j = _I(name)
        behind = depth[:, j] - head_depth
        conf[:, j] *= np.clip(1.0 - behind / 0.05, 0.15, 1.0)
    inside = (xy[..., 0] >= 0) & (xy[..., 0] < width) & (xy[..., 1] >= 0) & (xy[..., 1] < height)
    near_edge = (xy[..., 1] > height - 40) | (xy[..., 0] < 20) | (xy[..., 0] > width - 20)
    conf = np.where(near_edge, conf * 0.5, conf)
    conf = np.clip(conf, 0.0, 0.99)
    drop = np.zeros((T, 25), bool)
    for j in DROPPABLE:
        drop[:, j] = _bursts(rng, T, cfg.p_drop * (1.5 if j in (_I("RWrist"), _I("LWrist")) else 0.6), 3.0)
    keep = inside & ~drop & (conf >= cfg.conf_threshold)
    swapped = _bursts(rng, T, cfg.p_swap, 1.8)
    det = np.concatenate([xy, conf[..., None]], -1)
    full = rng.random(T) < 0.3
    for t in np.flatnonzero(swapped):
        for a, b in (FULL_SWAP if full[t] else ARM_SWAP):
            det[t, [a, b]] = det[t, [b, a]]
            keep[t, [a, b]] = keep[t, [b, a]]
    det[~keep] = 0.0
    absent = _bursts(rng, T, cfg.p_no_person, 2.5)
    det[absent] = 0.0
    det[:, :, :2] = np.round(det[:, :, :2], 3)
    det[:, :, 2] = np.round(det[:, :, 2], 6)

    extras = _extras(rng, T, width, height, shoulder_px, fps, cfg)
    people, slots = [], np.full(T, -1, np.int64)
    for t in range(T):
        frame = list(extras[t])
        if not absent[t] and keep[t].any():
            pos = 0 if (not frame or rng.random() < 0.7) else int(rng.integers(0, len(frame) + 1))
            frame.insert(pos, det[t])
            slots[t] = pos
        people.append(frame)
    return Detections(det, people, slots, swapped & ~absent)


def _extras(rng, T: int, width: int, height: int, shoulder_px: float, fps: float, cfg: DetectorConfig):
    out: list[list[np.ndarray]] = [[] for _ in range(T)]
    if rng.random() >= cfg.p_extra_talk:
        return out
    covered, t = 0, 0
    target = int(cfg.extra_frames * T)
    while covered < target and t < T:
        t = int(rng.integers(0, T))
        L = int(rng.integers(int(0.5 * fps), int(4 * fps)))
        kind = "audience" if rng.random() < 0.75 else "edge"
        scale = shoulder_px * (rng.uniform(0.6, 1.2) if kind == "audience" else rng.uniform(0.4, 0.7))
        if kind == "audience":
            base = np.array([rng.uniform(0.1, 0.9) * width, height - rng.uniform(5, 60)])
        else:
            base = np.array([rng.choice([rng.uniform(20, 120), rng.uniform(width - 120, width - 20)]),
                             rng.uniform(0.35, 0.6) * height])
        shape = {"Nose": (0, -0.55), "REye": (-0.08, -0.62), "LEye": (0.08, -0.62), "REar": (-0.18, -0.58),
                 "LEar": (0.18, -0.58), "Neck": (0, 0), "RShoulder": (-0.5, 0.05), "LShoulder": (0.5, 0.05),
                 "RElbow": (-0.6, 0.75), "LElbow": (0.6, 0.75)}
        wobble = smooth_noise(rng, L, 0.5 * fps, 0.03 * scale, dims=2)
        for k in range(L):
            if t + k >= T:
                break
            p = np.zeros((25, 3))
            for name, (dx, dy) in shape.items():
                x, y = base + wobble[k] + scale * np.array([dx, dy])
                c = rng.uniform(0.15, 0.7) * (0.6 if "Elbow" in name else 1.0)
                if 0 <= x < width and 0 <= y < height and c >= cfg.conf_threshold:
                    p[_I(name)] = (round(float(x), 3), round(float(y), 3), round(float(c), 6))
            if p[:, 2].any():
                out[t + k].append(p)
        covered += L
    return out


_EMPTY_KEYS = ("face_keypoints_2d", "hand_left_keypoints_2d", "hand_right_keypoints_2d", "pose_keypoints_3d",
               "face_keypoints_3d", "hand_left_keypoints_3d", "hand_right_keypoints_3d")


def openpose_json(people: list[np.ndarray]) -> str:
    """One frame as OpenPose 1.3 writes it (face and hands off): version first, then people."""
    ps = []
    for p in people:
        d = {"person_id": [-1], "pose_keypoints_2d": [float(v) for v in p.reshape(-1)]}
        d.update({k: [] for k in _EMPTY_KEYS})
        ps.append(d)
    return json.dumps({"version": 1.3, "people": ps}, separators=(",", ":"))
