"""A TED-like camera per talk: frontal-ish, 2-5 m away, slight yaw and elevation, focal length set so the
shoulders span a TED-like width on a 1280x720 frame, upper-body framing (legs mostly out of frame).

Pinhole model: x_cam = R @ (X + root) + t; u = fx * x / z + cx, v = fy * y / z + cy (pixels, +v down), where
X is the root-relative 3D (pelvis at the origin, +y up, +x the speaker's left, +z the speaker's forward) and
`root` the speaker's position on stage in the same axes.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .config import CameraConfig
from .motion import smooth_noise
from .speakers import Speaker


@dataclass(frozen=True)
class Camera:
    K: np.ndarray  # (3, 3)
    R: np.ndarray  # (3, 3) world (speaker axes) -> camera (x right, y down, z forward)
    t: np.ndarray  # (3,)
    width: int
    height: int
    distance: float
    yaw_deg: float
    elevation_deg: float
    shoulder_px: float  # nominal on-screen shoulder width

    def to_json(self) -> dict:
        r = lambda a: np.round(np.asarray(a, dtype=float), 6).tolist()  # noqa: E731
        return {"K": r(self.K), "R": r(self.R), "t": r(self.t), "width": self.width, "height": self.height,
                "distance_m": round(self.distance, 6), "yaw_deg": round(self.yaw_deg, 6),
                "elevation_deg": round(self.elevation_deg, 6), "shoulder_px": round(self.shoulder_px, 6)}


def _look_at(eye: np.ndarray, target: np.ndarray, roll: float) -> np.ndarray:
    fwd = target - eye
    fwd /= np.linalg.norm(fwd)
    right = np.cross(fwd, np.array([0.0, 1.0, 0.0]))
    right /= np.linalg.norm(right)
    down = np.cross(fwd, right)
    R = np.stack([right, down, fwd])
    c, s = np.cos(roll), np.sin(roll)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]]) @ R


def sample_camera(rng, spk: Speaker, cfg: CameraConfig) -> Camera:
    d = float(rng.uniform(*cfg.distance_m))
    yaw = float(rng.uniform(-cfg.yaw_deg, cfg.yaw_deg))
    el = float(rng.uniform(*cfg.elevation_deg))
    roll = float(np.radians(rng.uniform(-cfg.roll_deg, cfg.roll_deg)))
    sp = float(rng.uniform(*cfg.shoulder_px))
    f = sp * d / (2.0 * spk.shoulder_half)
    cx = cfg.width / 2.0 + float(rng.uniform(-8, 8))
    cy = cfg.height / 2.0 + float(rng.uniform(-8, 8))
    nose_h = 2.0 * spk.torso_half + spk.neck_head - 0.02
    look_y = nose_h - (cy - float(rng.uniform(*cfg.nose_y_px))) * d / f
    look_x = -float(rng.uniform(-cfg.offset_x_px, cfg.offset_x_px)) * d / f
    target = np.array([look_x, look_y, 0.0])
    ya, ea = np.radians(yaw), np.radians(el)
    eye = target + d * np.array([np.sin(ya) * np.cos(ea), np.sin(ea), np.cos(ya) * np.cos(ea)])
    R = _look_at(eye, target, roll)
    K = np.array([[f, 0.0, cx], [0.0, f, cy], [0.0, 0.0, 1.0]])
    return Camera(K, R, -R @ eye, cfg.width, cfg.height, d, yaw, el, sp)


def stage_walk(rng, n_frames: int, fps: float, walk_m: float) -> np.ndarray:
    """(T, 3) slow drift of the speaker's pelvis on stage (mostly lateral)."""
    root = np.zeros((n_frames, 3))
    if walk_m > 0:
        root[:, 0] = smooth_noise(rng, n_frames, 4.0 * fps, 0.6 * walk_m)
        root[:, 2] = smooth_noise(rng, n_frames, 5.0 * fps, 0.2 * walk_m)
    return root


def project(points: np.ndarray, cam: Camera, root: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
    """(T, J, 3) root-relative points -> ((T, J, 2) pixels, (T, J) depth in metres)."""
    X = points if root is None else points + root[:, None, :]
    Xc = X @ cam.R.T + cam.t
    z = Xc[..., 2]
    uv = np.stack([cam.K[0, 0] * Xc[..., 0] / z + cam.K[0, 2], cam.K[1, 1] * Xc[..., 1] / z + cam.K[1, 2]], -1)
    return uv, z
