"""Tiny pose sequences on the canonical skeleton (root-relative metres, +x the speaker's left, +y up, +z forward).

Two kinds of motion:
- typed gestures: arms posed by forward kinematics from bone angles in the body frame (theta from up, phi from
  forward towards the speaker's left; motion.playback.arm_positions), one motion per gesture type. An
  imagistic gesture goes through its concept's two key poses, a beat strokes the forearms, a no-gesture holds
  one of a few rest poses and drifts slowly to another;
- smooth gesturing (gesture_motion): a standing speaker who sways a little and moves both arms smoothly for as
  long as asked, the material a lifter learns from;
and body25_view, what a frontal camera and a detector make of a 3D sequence (BODY_25 pixels + confidence).
"""

from __future__ import annotations

import numpy as np

from tgt_dataset.motion.playback import REST_POSE, arm_positions
from tgt_dataset.skeletons import CANONICAL

J = CANONICAL.index
REST = REST_POSE - REST_POSE[0]  # pelvis at the origin (root_rel_m)
REST_ANGLES = np.array([[175, 0], [175, 0], [175, 0], [175, 0]], dtype=np.float64)  # arms hanging
NO_GESTURE_POSES = [
    np.array([[175, 0], [175, 0], [175, 0], [175, 0]], dtype=np.float64),  # hanging
    np.array([[160, -10], [95, 20], [160, 10], [95, -20]], dtype=np.float64),  # hands together in front
    np.array([[150, -60], [120, 60], [175, 0], [175, 0]], dtype=np.float64),  # right hand on the belly
]


def pose_arms(angles: np.ndarray, yaw_deg: float = 0.0) -> np.ndarray:
    """(T, 4, 2) (theta, phi) of r-upper, r-fore, l-upper, l-fore -> (T, 13, 3) canonical positions, the body
    turned by `yaw_deg` about +y."""
    pos = arm_positions(angles[..., 0], angles[..., 1], REST)
    c, s = np.cos(np.radians(yaw_deg)), np.sin(np.radians(yaw_deg))
    rot = np.array([[c, 0, s], [0, 1, 0], [-s, 0, c]])
    return (pos @ rot.T).astype(np.float32)


def concept_keys(rng, n_concepts):
    """Each concept: 2 key poses of (theta, phi) per bone, far enough apart from the others."""
    out = []
    while len(out) < n_concepts:
        keys = np.stack([np.stack([rng.uniform(40, 150, 4), rng.uniform(-100, 100, 4)], -1) for _ in range(2)])
        keys[:, 0:2, 1] = -np.abs(keys[:, 0:2, 1])  # right arm towards the right
        keys[:, 2:4, 1] = np.abs(keys[:, 2:4, 1])
        if all(np.abs(keys - o).mean() > 25 for o in out):
            out.append(keys)
    return out


def interpolate_keys(keys: np.ndarray, times: np.ndarray, n: int) -> np.ndarray:
    """(K, 4, 2) key angles at frame times (K,) -> (n, 4, 2), smoothstep between keys."""
    f = np.arange(n, dtype=np.float64)
    out = np.empty((n,) + keys.shape[1:])
    seg = np.clip(np.searchsorted(times, f, side="right") - 1, 0, len(times) - 2)
    u = np.clip((f - times[seg]) / (times[seg + 1] - times[seg]), 0, 1)
    u = (u * u * (3 - 2 * u))[:, None, None]
    out[:] = keys[seg] * (1 - u) + keys[seg + 1] * u
    return out


def imagistic_motion(rng, keys, n):
    """(n, 4, 2) angles: from rest through the concept's key poses (a few degrees off) back to rest."""
    jitter = rng.normal(0, 5, keys.shape)
    k = np.concatenate([REST_ANGLES[None], keys + jitter, REST_ANGLES[None]])
    inner = np.sort(rng.uniform(0.25, 0.75, 2)) * (n - 1)
    times = np.array([0.0, inner[0], inner[1], n - 1.0])
    return interpolate_keys(k, times, n)


def beat_motion(rng, n, strokes):
    """(n, 4, 2) angles: `strokes` forearm strokes from a raised-forearm base pose."""
    base = np.array([[165, -10], [100, -20], [165, 10], [100, 20]], dtype=np.float64) + rng.normal(0, 4, (4, 2))
    f = np.arange(n) / max(n - 1, 1)
    amp = rng.uniform(18, 30)
    wave = np.abs(np.sin(np.pi * strokes * f)) * amp
    ang = np.repeat(base[None], n, axis=0)
    ang[:, 1, 0] -= wave
    ang[:, 3, 0] -= wave * rng.uniform(0.3, 1.0)
    return ang


def no_gesture_motion(rng, n):
    """(n, 4, 2) angles: a slow drift between two of the rest poses."""
    a, b = rng.choice(len(NO_GESTURE_POSES), 2)
    keys = np.stack([NO_GESTURE_POSES[a], NO_GESTURE_POSES[b]]) + rng.normal(0, 2, (2, 4, 2))
    return interpolate_keys(keys, np.array([0.0, n - 1.0]), n)


def typed_gesture(rng, gesture_type: str, n: int, keys: np.ndarray | None = None) -> np.ndarray:
    """(n, 13, 3) one gesture of `gesture_type` (an imagistic one through its concept's `keys`), the body turned
    a few degrees."""
    yaw = rng.normal(0, 8)
    if gesture_type == "Imagistic":
        ang = imagistic_motion(rng, keys, n)
    elif gesture_type == "Beat":
        ang = beat_motion(rng, n, int(rng.integers(2, 5)))
    else:
        ang = no_gesture_motion(rng, n)
    return pose_arms(ang, yaw)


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


def body25_view(pos: np.ndarray, seed: int = 0, distance: float = 3.0, focal: float = 1500.0,
                legs_conf: float = 0.9):
    """Project canonical 3D through a fixed frontal camera into BODY_25 pixels + confidence (ears placed
    beside the head, legs and feet missing; a joint missing in 3D is missing in 2D with confidence 0)."""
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
