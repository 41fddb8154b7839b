"""Motion features for clustering imagistic gestures (docs/decisions/imagistic-clusters.md).

A gesture becomes a path in the speaker's own body frame (forward, left, up from the shoulders and spine, as
Labanotation defines it), so the speaker's position and facing direction drop out:
  - "wrists" (default): both wrists relative to the shoulder midpoint, divided by the speaker's arm length
    (upper arm + forearm, so body size drops out too);
  - "bones": the four arm bones (upper arm and forearm of each side) as unit vectors.
The path is cropped to its stroke region (the frames far from both the first and the last pose, which drops
most of the preparation from and the retraction to rest), then resampled at a fixed number of points evenly
spaced along its length ("arclength": how fast the speaker moves or how long they hold no longer matters) or
in time ("time").
"""

from __future__ import annotations

import numpy as np
from scipy.ndimage import gaussian_filter1d

from tgt_dataset.motion.laban import body_frame, limb_vectors
from tgt_dataset.skeletons import CANONICAL
from tgt_dataset.timeseries import resample_length

_J = {n: CANONICAL.index(n) for n in ("spine", "l_shoulder", "r_shoulder", "l_elbow", "r_elbow", "l_wrist",
                                       "r_wrist")}
N_BONES = 4  # right upper arm, right forearm, left upper arm, left forearm (laban.LIMBS order)
_MIRROR_BONES = np.array([2, 3, 0, 1])
REPRESENTATIONS = ("wrists", "bones")
PARAMETRISATIONS = ("arclength", "time")
MIRRORS = ("none", "dominant")


def _frame(m: np.ndarray) -> np.ndarray:
    return body_frame(m[:, _J["l_shoulder"]], m[:, _J["r_shoulder"]], m[:, _J["spine"]])


def bone_directions(motion: np.ndarray) -> np.ndarray:
    """(T, 13, 3) canonical positions -> (T, 4, 3) unit bone vectors in the per-frame body frame
    (components along forward, left, up), in laban.LIMBS order."""
    m = np.asarray(motion, dtype=np.float64)
    vec = limb_vectors(m[:, _J["l_shoulder"]], m[:, _J["r_shoulder"]], m[:, _J["l_elbow"]], m[:, _J["r_elbow"]],
                       m[:, _J["l_wrist"]], m[:, _J["r_wrist"]])
    local = np.einsum("tij,tlj->tli", _frame(m), vec)
    with np.errstate(invalid="ignore", divide="ignore"):
        return local / np.linalg.norm(local, axis=-1, keepdims=True)


def wrist_positions(motion: np.ndarray) -> np.ndarray:
    """(T, 13, 3) -> (T, 2, 3): right and left wrist relative to the shoulder midpoint, in the per-frame body
    frame (forward, left, up), in units of the speaker's mean arm length."""
    m = np.asarray(motion, dtype=np.float64)
    centre = 0.5 * (m[:, _J["l_shoulder"]] + m[:, _J["r_shoulder"]])
    arm = np.mean([np.linalg.norm(m[:, _J[f"{s}_elbow"]] - m[:, _J[f"{s}_shoulder"]], axis=1).mean()
                   + np.linalg.norm(m[:, _J[f"{s}_wrist"]] - m[:, _J[f"{s}_elbow"]], axis=1).mean() for s in "lr"])
    w = np.stack([m[:, _J["r_wrist"]] - centre, m[:, _J["l_wrist"]] - centre], axis=1)
    return np.einsum("tij,tlj->tli", _frame(m), w) / max(arm, 1e-6)


def mirror_parts(x: np.ndarray) -> np.ndarray:
    """The mirrored gesture of (T, P, 3) body-frame parts (4 bones or 2 wrists): sides swapped, the
    left/right component negated."""
    order = _MIRROR_BONES if x.shape[-2] == N_BONES else np.array([1, 0])
    out = x[..., order, :].copy()
    out[..., 1] *= -1
    return out


mirror_directions = mirror_parts


def dominant_side_is_left(x: np.ndarray) -> bool:
    """True when the left wrist (or forearm) travels further than the right one."""
    step = np.linalg.norm(np.diff(x, axis=0), axis=-1)  # (T-1, P)
    right, left = (1, 3) if x.shape[-2] == N_BONES else (0, 1)
    return bool(step[:, left].sum() > step[:, right].sum())


def stroke_region(x: np.ndarray, threshold: float) -> slice:
    """Frames whose distance to both the first and the last pose is at least `threshold` times the largest
    such distance: where the hands are furthest from where the gesture starts and ends. 0 keeps everything."""
    if threshold <= 0 or x.shape[0] < 3:
        return slice(0, x.shape[0])
    flat = x.reshape(x.shape[0], -1)
    d = np.minimum(np.linalg.norm(flat - flat[:1], axis=1), np.linalg.norm(flat - flat[-1:], axis=1))
    if d.max() <= 1e-9:
        return slice(0, x.shape[0])
    keep = np.flatnonzero(d >= threshold * d.max())
    return slice(int(keep[0]), int(keep[-1]) + 1)


def resample_arclength(path: np.ndarray, steps: int, smooth_sigma: float = 1.5) -> np.ndarray:
    """(T, D) path -> (steps, D) points evenly spaced along its length (after light Gaussian smoothing, so
    jitter while the arms hold still adds little length). A path that never moves repeats its mean."""
    p = np.asarray(path, dtype=np.float64)
    if smooth_sigma > 0 and p.shape[0] > 2:
        p = gaussian_filter1d(p, smooth_sigma, axis=0, mode="nearest")
    seg = np.linalg.norm(np.diff(p, axis=0), axis=1)
    s = np.concatenate([[0.0], np.cumsum(seg)])
    if s[-1] <= 1e-9:
        return np.repeat(p.mean(axis=0, keepdims=True), steps, axis=0)
    u = np.linspace(0.0, s[-1], steps)
    return np.stack([np.interp(u, s, p[:, j]) for j in range(p.shape[1])], axis=1)


def trajectory_features(motion: np.ndarray, steps: int = 16, mirror: str = "none",
                        parametrisation: str = "arclength", representation: str = "wrists",
                        crop: float = 0.7) -> np.ndarray:
    """(T, 13, 3) motion -> (steps * D,) float32 (D = 6 for wrists, 12 for bones).

    mirror: "none" keeps the sides as performed; "dominant" mirrors gestures led by the left hand so the more
    active hand is always the right one (one-handed gestures of either hand then meet, but so do gestures
    that differ only by side, like pointing left and right). crop: stroke_region's threshold (0: whole)."""
    for name, value, allowed in (("mirror", mirror, MIRRORS), ("parametrisation", parametrisation, PARAMETRISATIONS),
                                 ("representation", representation, REPRESENTATIONS)):
        if value not in allowed:
            raise ValueError(f"{name} must be one of {allowed}, got {value!r}")
    x = wrist_positions(motion) if representation == "wrists" else bone_directions(motion)
    if mirror == "dominant" and dominant_side_is_left(x):
        x = mirror_parts(x)
    x = x[stroke_region(x, crop)]
    flat = x.reshape(x.shape[0], -1)
    if parametrisation == "time":
        return resample_length(flat.astype(np.float32), steps, shorten="interpolate", exact_frames=False,
                               dtype=np.float32).reshape(-1)
    return resample_arclength(flat, steps).astype(np.float32).reshape(-1)


def feature_matrix(motions: list[np.ndarray], steps: int = 16, mirror: str = "none",
                   parametrisation: str = "arclength", representation: str = "wrists",
                   crop: float = 0.7) -> np.ndarray:
    """One row of trajectory features per motion, (n, steps * D) float32."""
    d = 6 if representation == "wrists" else N_BONES * 3
    if not motions:
        return np.zeros((0, steps * d), dtype=np.float32)
    return np.stack([trajectory_features(m, steps, mirror, parametrisation, representation, crop)
                     for m in motions]).astype(np.float32)
