"""Kinect v2 joint CSV export of lifted poses (LabanEditor input, algorithms.md §1.4)."""

from __future__ import annotations

import numpy as np

from tgt_dataset.export.kinect_csv import kinect_rows
from tgt_dataset.skeletons import CANONICAL, KINECT_SOURCES, canonical_to_kinect, get_skeleton

_K = get_skeleton("kinect_v2")


def kinect_states(filled: np.ndarray, missing: np.ndarray) -> np.ndarray:
    """(T, 13) canonical filled/missing masks -> (T, 25) Kinect tracking states, each the worst of the canonical
    joints the Kinect joint is made from (skeletons.KINECT_SOURCES): 2 observed, 1 filled (inferred), 0 no
    value (legs below the hips)."""
    t = filled.shape[0]
    states = np.zeros((t, _K.n_joints), dtype=np.int8)
    for kname, canon in KINECT_SOURCES.items():
        idx = [CANONICAL.index(c) for c in canon]
        st = np.where(filled[:, idx].any(1), 1, 2)
        states[:, _K.index(kname)] = np.where(missing[:, idx].any(1), 0, st)
    return states


def kinect_csv(positions: np.ndarray, filled: np.ndarray, fps: float, depth_m: float = 2.5) -> str:
    """Root-relative canonical poses (T, 13, 3) -> Kinect CSV text: `ms, 25 x (x, y, z, state),` per row,
    times in whole milliseconds from the clip start, the pelvis placed `depth_m` in front of the sensor.
    Joints without a value (legs, lost frames) are written as 0, 0, 0 with state 0."""
    k = canonical_to_kinect(np.asarray(positions, dtype=np.float32)).astype(np.float64)
    k[..., 2] += depth_m
    missing = np.isnan(positions).any(-1)
    states = kinect_states(np.asarray(filled, dtype=bool), missing)
    states[np.isnan(k).any(-1)] = 0
    k = np.where(states[..., None] == 0, 0.0, k)
    lines = kinect_rows([str(int(round(1000.0 * i / fps))) for i in range(len(k))], k, states)
    return "\n".join(lines) + ("\n" if lines else "")
