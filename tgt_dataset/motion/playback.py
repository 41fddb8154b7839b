"""Playback: a Labanotation score back to 3D arm motion on the canonical skeleton.

Level -> zenith theta (High 45, Normal 90, Low 135, Place High 5, Place Low 175 degrees), direction -> azimuth
phi (Forward 0, Left Forward 45, Left 90, Left Backward 135, Backward 180, Right Backward -135, Right -90,
Right Forward -45), interpolated linearly in (theta, phi) between keyframes and held before the first and
after the last. Place states have no azimuth: they borrow the limb's neighbouring one, so an arm lowered to
Place Low does not swing round on the way. Azimuths take the short way round (Right Backward -> Backward
goes through 180, not through 0). Head and rotation columns are not played (the torso stays still).
"""

from __future__ import annotations

import numpy as np

from .laban import DIRECTIONS, N_STATES, body_frame

_LEVEL_THETA = (45.0, 90.0, 135.0)
_DIRECTION_PHI = (0.0, 45.0, 90.0, 135.0, 180.0, -135.0, -90.0, -45.0)
STATE_THETA = np.array([_LEVEL_THETA[lv] for _ in DIRECTIONS for lv in range(3)] + [5.0, 175.0, 175.0])
STATE_PHI = np.array([_DIRECTION_PHI[d] for d in range(len(DIRECTIONS)) for _ in range(3)] + [np.nan] * 3)
assert STATE_THETA.shape == STATE_PHI.shape == (N_STATES,)  # Place Normal is played as Place Low

# Canonical rest pose (metres; +x the speaker's left, +y up, +z forward), arms hanging; bone lengths.
REST_POSE = np.array([
    [0.00, 1.00, 0.00],  # pelvis
    [0.00, 1.20, 0.00],  # spine
    [0.00, 1.47, 0.00],  # neck
    [0.00, 1.62, 0.00],  # head
    [0.00, 1.62, 0.10],  # nose
    [0.18, 1.45, 0.00],  # l_shoulder
    [0.18, 1.17, 0.00],  # l_elbow
    [0.18, 0.92, 0.00],  # l_wrist
    [-0.18, 1.45, 0.00],  # r_shoulder
    [-0.18, 1.17, 0.00],  # r_elbow
    [-0.18, 0.92, 0.00],  # r_wrist
    [0.10, 0.97, 0.00],  # l_hip
    [-0.10, 0.97, 0.00],  # r_hip
], dtype=np.float64)
UPPER_ARM_M = 0.28
FOREARM_M = 0.25
_SHOULDER = {"l": 5, "r": 8}
_ELBOW = {"l": 6, "r": 9}
_WRIST = {"l": 7, "r": 10}


def state_angles(codes) -> tuple[np.ndarray, np.ndarray]:
    """State codes -> (theta, phi) in degrees; phi is NaN for Place states and for unknown (-1) codes."""
    c = np.asarray(codes, dtype=np.int64)
    ok = (c >= 0) & (c < N_STATES)
    theta = np.where(ok, STATE_THETA[np.where(ok, c, 0)], np.nan)
    phi = np.where(ok, STATE_PHI[np.where(ok, c, 0)], np.nan)
    return theta, phi


def _fill_place_phi(phi: np.ndarray) -> np.ndarray:
    """(K,) azimuths with NaN (Place) -> previous known azimuth, else the next, else 0."""
    known = ~np.isnan(phi)
    if not known.any():
        return np.zeros_like(phi)
    idx = np.where(known, np.arange(phi.shape[0]), -1)
    prev = np.maximum.accumulate(idx)
    first = int(np.flatnonzero(known)[0])
    return phi[np.where(prev >= 0, prev, first)]


def _unwrap(phi: np.ndarray) -> np.ndarray:
    """Successive azimuths made continuous so that interpolation takes the short way round."""
    step = (np.diff(phi) + 180.0) % 360.0 - 180.0
    return np.concatenate([phi[:1], phi[:1] + np.cumsum(step)])


def interpolate_angles(key_times_ms, codes, times_ms) -> tuple[np.ndarray, np.ndarray]:
    """(K,) keyframe times, (K, L) state codes, (T,) query times -> theta, phi (T, L) in degrees."""
    kt = np.asarray(key_times_ms, dtype=np.float64)
    theta_k, phi_k = state_angles(np.asarray(codes).reshape(kt.shape[0], -1))
    t = np.asarray(times_ms, dtype=np.float64)
    theta = np.empty((t.shape[0], theta_k.shape[1]))
    phi = np.empty_like(theta)
    for limb in range(theta_k.shape[1]):
        theta[:, limb] = np.interp(t, kt, theta_k[:, limb])
        phi[:, limb] = np.interp(t, kt, _unwrap(_fill_place_phi(phi_k[:, limb])))
    return theta, phi


def angles_to_vectors(theta, phi, frame) -> np.ndarray:
    """theta, phi (..., L) degrees and a (3, 3) body frame (rows forward, left, up) -> (..., L, 3) unit vectors."""
    th, ph = np.radians(theta), np.radians(phi)
    local = np.stack([np.sin(th) * np.cos(ph), np.sin(th) * np.sin(ph), np.cos(th)], axis=-1)
    return local @ np.asarray(frame, dtype=np.float64)


def arm_positions(theta, phi, rest=REST_POSE, upper_arm_m: float = UPPER_ARM_M,
                  forearm_m: float = FOREARM_M) -> np.ndarray:
    """(T, 4) limb angles in laban.LIMBS order -> (T, 13, 3) canonical positions (torso from `rest`)."""
    rest = np.asarray(rest, dtype=np.float64)
    frame = body_frame(rest[_SHOULDER["l"]], rest[_SHOULDER["r"]], rest[1])
    v = angles_to_vectors(theta, phi, frame)  # (T, 4, 3)
    out = np.repeat(rest[None], v.shape[0], axis=0)
    for side, upper, fore in (("r", 0, 1), ("l", 2, 3)):
        elbow = rest[_SHOULDER[side]] + upper_arm_m * v[:, upper]
        out[:, _ELBOW[side]] = elbow
        out[:, _WRIST[side]] = elbow + forearm_m * v[:, fore]
    return out


def play_score(score, times_ms=None, fps: float = 30.0, rest=REST_POSE) -> tuple[np.ndarray, np.ndarray]:
    """Score -> (times_ms (T,), positions (T, 13, 3) float32 on the canonical skeleton).

    Without `times_ms`, samples at `fps` from the first keyframe to the last (both included)."""
    if len(score) == 0:
        raise ValueError(f"score {score.name!r} has no keyframes")
    if times_ms is None:
        t0, t1 = float(score.times_ms[0]), float(score.times_ms[-1])
        times_ms = t0 + np.arange(int(np.floor((t1 - t0) * fps / 1000.0 + 1e-9)) + 1) * 1000.0 / fps
        if times_ms[-1] < t1:
            times_ms = np.append(times_ms, t1)
    times_ms = np.asarray(times_ms, dtype=np.float64)
    theta, phi = interpolate_angles(score.times_ms, score.limbs, times_ms)
    return times_ms, arm_positions(theta, phi, rest).astype(np.float32)

