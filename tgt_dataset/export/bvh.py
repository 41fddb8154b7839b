"""Canonical 3D joint positions -> BVH with joint rotations, for avatar tools.

The hierarchy is the canonical skeleton; offsets come from a rest pose (bone lengths of the motion, directions of
a neutral standing pose). Each joint's rotation turns its rest child directions onto the observed ones in its
parent's frame (Kabsch over the children; a joint with one child takes the smallest such rotation, so twist is
not recovered from positions alone). Positions are in centimetres, as most BVH tools expect."""

from __future__ import annotations

import numpy as np
from scipy.spatial.transform import Rotation

from ..skeletons import CANONICAL

# Neutral standing directions (unit vectors, project axes) of each bone child <- parent.
_REST_DIRS = {
    "spine": (0, 1, 0), "neck": (0, 1, 0), "head": (0, 1, 0), "nose": (0, 0.3, 1),
    "l_shoulder": (1, -0.15, 0), "l_elbow": (0, -1, 0), "l_wrist": (0, -1, 0),
    "r_shoulder": (-1, -0.15, 0), "r_elbow": (0, -1, 0), "r_wrist": (0, -1, 0),
    "l_hip": (1, -0.4, 0), "r_hip": (-1, -0.4, 0),
}
CHILDREN = {j: [c for c, p in enumerate(CANONICAL.parents) if p == j] for j in range(CANONICAL.n_joints)}


_ARM = ("l_elbow", "l_wrist", "r_elbow", "r_wrist")


def rest_offsets(positions: np.ndarray) -> np.ndarray:
    """(13, 3) offsets of each joint from its parent. Arms hang straight down in the rest pose (so avatar
    tools see arm rotations relative to a neutral pose); the torso, head and shoulder girdle keep the speaker's
    own median geometry, so the joints with several children fit them rigidly."""
    off = np.zeros((CANONICAL.n_joints, 3))
    for c, p in enumerate(CANONICAL.parents):
        if p < 0:
            continue
        bone = positions[:, c] - positions[:, p]
        name = CANONICAL.joint_names[c]
        length = np.nanmedian(np.linalg.norm(bone, axis=-1))
        if name in _ARM or not np.isfinite(length):
            d = np.asarray(_REST_DIRS[name], float)
            off[c] = d / np.linalg.norm(d) * (length if np.isfinite(length) else 0.1)
        else:
            off[c] = np.nanmedian(bone, axis=0)
    return off


def _best_rotation(rest: np.ndarray, target: np.ndarray) -> np.ndarray:
    """Rotation matrix R minimising Σ |R rest_i - target_i|² (rest, target: (n, 3))."""
    if len(rest) == 1:
        a = rest[0] / np.linalg.norm(rest[0])
        b = target[0] / max(np.linalg.norm(target[0]), 1e-9)
        v, c = np.cross(a, b), float(np.dot(a, b))
        if np.linalg.norm(v) < 1e-9:
            if c > 0:
                return np.eye(3)
            axis = np.cross(a, [1, 0, 0] if abs(a[0]) < 0.9 else [0, 1, 0])
            return Rotation.from_rotvec(np.pi * axis / np.linalg.norm(axis)).as_matrix()
        k = np.array([[0, -v[2], v[1]], [v[2], 0, -v[0]], [-v[1], v[0], 0]])
        return np.eye(3) + k + k @ k * (1 / (1 + c))
    r, _ = Rotation.align_vectors(target, rest)
    return r.as_matrix()


def positions_to_rotations(positions: np.ndarray, offsets: np.ndarray) -> np.ndarray:
    """(T, 13, 3) positions -> (T, 13, 3, 3) local rotation matrices (leaves identity)."""
    t = len(positions)
    local = np.tile(np.eye(3), (t, CANONICAL.n_joints, 1, 1))
    glob = np.tile(np.eye(3), (t, CANONICAL.n_joints, 1, 1))
    for j in range(CANONICAL.n_joints):  # parents come before children in the canonical order
        p = CANONICAL.parents[j]
        parent_g = glob[:, p] if p >= 0 else np.tile(np.eye(3), (t, 1, 1))
        kids = CHILDREN[j]
        if not kids:
            glob[:, j] = parent_g
            continue
        for f in range(t):
            target = np.stack([positions[f, c] - positions[f, j] for c in kids])
            target = parent_g[f].T @ target.T
            local[f, j] = _best_rotation(offsets[kids], target.T)
        glob[:, j] = parent_g @ local[:, j]
    return local


def write_bvh(path, positions: np.ndarray, fps: float, scale: float = 100.0) -> None:
    """Write (T, 13, 3) canonical positions (metres) as BVH (ZXY Euler channels, centimetres by default)."""
    pos = np.asarray(positions, float)
    pos = np.where(np.isnan(pos), np.nanmean(pos, axis=0, keepdims=True), pos)
    pos = np.nan_to_num(pos)
    offsets = rest_offsets(pos)
    local = positions_to_rotations(pos, offsets)
    names = CANONICAL.joint_names
    lines = ["HIERARCHY"]

    def emit(j: int, depth: int) -> None:
        ind = "  " * depth
        kind = "ROOT" if CANONICAL.parents[j] < 0 else "JOINT"
        o = offsets[j] * scale
        lines.append(f"{ind}{kind} {names[j]}")
        lines.append(f"{ind}{{")
        lines.append(f"{ind}  OFFSET {o[0]:.4f} {o[1]:.4f} {o[2]:.4f}")
        if kind == "ROOT":
            lines.append(f"{ind}  CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation")
        else:
            lines.append(f"{ind}  CHANNELS 3 Zrotation Xrotation Yrotation")
        if CHILDREN[j]:
            for c in CHILDREN[j]:
                emit(c, depth + 1)
        else:
            lines.append(f"{ind}  End Site")
            lines.append(f"{ind}  {{")
            lines.append(f"{ind}    OFFSET 0.0000 {2.0:.4f} 0.0000")
            lines.append(f"{ind}  }}")
        lines.append(f"{ind}}}")

    emit(0, 0)
    order = []

    def walk(j):
        order.append(j)
        for c in CHILDREN[j]:
            walk(c)

    walk(0)
    eulers = Rotation.from_matrix(local.reshape(-1, 3, 3)).as_euler("ZXY", degrees=True).reshape(len(pos), -1, 3)
    lines += ["MOTION", f"Frames: {len(pos)}", f"Frame Time: {1.0 / fps:.6f}"]
    for f in range(len(pos)):
        vals = list(pos[f, 0] * scale)
        for j in order:
            vals += list(eulers[f, j])
        lines.append(" ".join(f"{v:.4f}" for v in vals))
    with open(path, "w") as fh:
        fh.write("\n".join(lines) + "\n")


def bvh_forward_kinematics(offsets: np.ndarray, root_pos: np.ndarray, local: np.ndarray) -> np.ndarray:
    """Positions from offsets (13,3), root positions (T,3) and local rotations (T,13,3,3) (for tests)."""
    t = len(root_pos)
    out = np.zeros((t, CANONICAL.n_joints, 3))
    glob = np.zeros((t, CANONICAL.n_joints, 3, 3))
    for j in range(CANONICAL.n_joints):
        p = CANONICAL.parents[j]
        if p < 0:
            glob[:, j] = local[:, j]
            out[:, j] = root_pos
        else:
            glob[:, j] = glob[:, p] @ local[:, j]
            out[:, j] = out[:, p] + np.einsum("tij,j->ti", glob[:, p], offsets[j])
    return out
