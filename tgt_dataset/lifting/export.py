"""Kinect v2 joint CSV export of lifted poses (LabanEditor input, algorithms.md §1.4)."""

from __future__ import annotations

import numpy as np

from tgt_dataset.skeletons import CANONICAL, canonical_to_kinect, get_skeleton

_K = get_skeleton("kinect_v2")
# Kinect joint -> the canonical joints it is made from (its tracking state is the worst of theirs).
_SOURCES = {
    "spineBase": ("pelvis",), "spineMid": ("spine",), "spineShoulder": ("neck",), "head": ("head",),
    "neck": ("neck", "head"), "shoulderL": ("l_shoulder",), "shoulderR": ("r_shoulder",),
    "elbowL": ("l_elbow",), "elbowR": ("r_elbow",), "wristL": ("l_wrist",), "wristR": ("r_wrist",),
    "hipL": ("l_hip",), "hipR": ("r_hip",),
    # hands, hand tips and thumbs are extrapolated along the forearm
    "handL": ("l_wrist", "l_elbow"), "handTipL": ("l_wrist", "l_elbow"), "thumbL": ("l_wrist", "l_elbow"),
    "handR": ("r_wrist", "r_elbow"), "handTipR": ("r_wrist", "r_elbow"), "thumbR": ("r_wrist", "r_elbow"),
}


def kinect_states(filled: np.ndarray, missing: np.ndarray) -> np.ndarray:
    """(T, 13) canonical filled/missing masks -> (T, 25) Kinect tracking states: 2 observed, 1 filled
    (inferred), 0 no value (legs below the hips)."""
    t = filled.shape[0]
    states = np.zeros((t, _K.n_joints), dtype=np.int8)
    for kname, canon in _SOURCES.items():
        idx = [CANONICAL.index(c) for c in canon]
        st = np.where(filled[:, idx].any(1), 1, 2)
        states[:, _K.index(kname)] = np.where(missing[:, idx].any(1), 0, st)
    return states


def kinect_csv(positions: np.ndarray, filled: np.ndarray, fps: float, depth_m: float = 2.5) -> str:
    """Root-relative canonical poses (T, 13, 3) -> Kinect CSV text: `ms, 25 x (x, y, z, state),` per row,
    times in milliseconds from the clip start, the pelvis placed `depth_m` in front of the sensor.
    Joints without a value (legs, lost frames) are written as 0, 0, 0 with state 0."""
    k = canonical_to_kinect(np.asarray(positions, dtype=np.float32)).astype(np.float64)
    k[..., 2] += depth_m
    missing = np.isnan(positions).any(-1)
    states = kinect_states(np.asarray(filled, dtype=bool), missing)
    states[np.isnan(k).any(-1)] = 0
    k = np.where(states[..., None] == 0, 0.0, k)
    lines = []
    for i in range(len(k)):
        ms = int(round(1000.0 * i / fps))
        fields = [str(ms)]
        for j in range(_K.n_joints):
            x, y, z = k[i, j]
            fields += [f"{x:.6f}", f"{y:.6f}", f"{z:.6f}", str(int(states[i, j]))]
        lines.append(",".join(fields) + ",")
    return "\n".join(lines) + ("\n" if lines else "")
