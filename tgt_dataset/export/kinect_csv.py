"""Canonical 3D -> Kinect v2 joint CSV (algorithms.md §1.4), the input of Microsoft's LabanEditor."""

from __future__ import annotations

import numpy as np

from ..skeletons import _KINECT_TO_CANONICAL, CANONICAL, KINECT_DERIVED, canonical_to_kinect, get_skeleton


def kinect_states(positions: np.ndarray, filled: np.ndarray | None) -> np.ndarray:
    """(T, 25) tracking states: 2 tracked, 1 inferred (filled or derived), 0 not tracked."""
    kin = get_skeleton("kinect_v2")
    k = canonical_to_kinect(np.asarray(positions, np.float32))
    state = np.where(np.isnan(k).any(-1), 0, 2).astype(int)
    if filled is not None:
        for canon, (kname,) in _KINECT_TO_CANONICAL.items():
            j = kin.index(kname)
            state[:, j] = np.where(filled[:, CANONICAL.index(canon)] & (state[:, j] > 0), 1, state[:, j])
    for name in KINECT_DERIVED:  # hands from the forearm, neck between spineShoulder and head: never tracked
        j = kin.index(name)
        state[:, j] = np.minimum(state[:, j], 1)
    return state


def kinect_rows(stamps: list[str], k: np.ndarray, states: np.ndarray) -> list[str]:
    """One CSV row per frame: `stamp, 25 × (x, y, z, state),` with the trailing comma Kinect tools write."""
    lines = []
    for f, stamp in enumerate(stamps):
        parts = [stamp]
        for j in range(k.shape[1]):
            x, y, z = k[f, j]
            parts += [f"{x:.6f}", f"{y:.6f}", f"{z:.6f}", str(int(states[f, j]))]
        lines.append(",".join(parts) + ",")
    return lines


def kinect_csv_text(positions: np.ndarray, fps: float, filled: np.ndarray | None = None,
                    start_ms: float = 0.0) -> str:
    """Rows `timestamp_ms, 25 × (x, y, z, state),` (milliseconds to 3 decimals from start_ms).
    Missing joints are written as 0 with state 0."""
    k = np.nan_to_num(canonical_to_kinect(np.asarray(positions, np.float32)))
    stamps = [f"{start_ms + 1000.0 * f / fps:.3f}" for f in range(len(k))]
    return "\n".join(kinect_rows(stamps, k, kinect_states(positions, filled))) + "\n"
