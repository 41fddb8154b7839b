"""Virtual pinhole cameras for training and evaluating the lifter. Pure, batched, shape-checked.

World = the project axes of a root-relative pose (metres, +y up, +x the speaker's left, +z the speaker's
forward), pelvis at the origin. Camera = OpenCV axes (x right, y down, z forward), `X_cam = R @ X_world + t`.
A camera in front of a speaker who faces +z sees the speaker's left (+x) on the image's right, so image +x is
world +x, image +y is world -y.
"""

from __future__ import annotations

from dataclasses import dataclass, fields

import numpy as np

from tgt_dataset.errors import TgtError

IMAGE_SIZE = (1280, 720)  # width, height in px: TED videos at 720p


def _check(a: np.ndarray, shape: tuple, name: str) -> np.ndarray:
    """`shape` uses -1 for any size; leading batch dimensions are allowed before it."""
    a = np.asarray(a, dtype=np.float64)
    tail = a.shape[a.ndim - len(shape):] if a.ndim >= len(shape) else None
    if tail is None or any(s != -1 and s != d for s, d in zip(shape, tail)):
        raise TgtError(f"{name} must have shape (..., {', '.join('n' if s == -1 else str(s) for s in shape)}), "
                       f"got {a.shape}")
    return a


def _unit(v: np.ndarray) -> np.ndarray:
    n = np.linalg.norm(v, axis=-1, keepdims=True)
    if np.any(n < 1e-9):
        raise TgtError("degenerate camera: zero-length axis (eye equals target, or forward parallel to up)")
    return v / n


def look_at(eye, target, up=(0.0, 1.0, 0.0), roll=0.0) -> tuple[np.ndarray, np.ndarray]:
    """Extrinsics of cameras at `eye` (..., 3) looking at `target` (..., 3); `roll` (...) in radians about
    the optical axis. Returns R (..., 3, 3) world->camera and t (..., 3)."""
    eye = _check(eye, (3,), "eye")
    target = _check(target, (3,), "target")
    up = np.broadcast_to(_check(up, (3,), "up"), np.broadcast_shapes(eye.shape, target.shape))
    z = _unit(target - eye)
    x = _unit(np.cross(z, up))
    y = np.cross(z, x)  # points down in the image for an upright camera
    roll = np.asarray(roll, dtype=np.float64)[..., None]
    c, s = np.cos(roll), np.sin(roll)
    x, y = c * x + s * y, -s * x + c * y
    r = np.stack([x, y, z], axis=-2)
    t = -np.einsum("...ij,...j->...i", r, eye)
    return r, t


def intrinsics(focal_px, width: int = IMAGE_SIZE[0], height: int = IMAGE_SIZE[1]) -> np.ndarray:
    """Pinhole K (..., 3, 3) with square pixels and the principal point at the image centre."""
    f = np.asarray(focal_px, dtype=np.float64)
    if np.any(f <= 0):
        raise TgtError(f"focal length must be positive, got {f.min()}")
    k = np.zeros(f.shape + (3, 3))
    k[..., 0, 0] = f
    k[..., 1, 1] = f
    k[..., 0, 2] = width / 2.0
    k[..., 1, 2] = height / 2.0
    k[..., 2, 2] = 1.0
    return k


def world_to_camera(points, r, t) -> np.ndarray:
    """points (N, J, 3), R (N, 3, 3), t (N, 3) -> camera coordinates (N, J, 3)."""
    points = _check(points, (-1, 3), "points")
    r = _check(r, (3, 3), "R")
    t = _check(t, (3,), "t")
    return np.einsum("...ij,...kj->...ki", r, points) + t[..., None, :]


def project(points, r, t, k) -> tuple[np.ndarray, np.ndarray]:
    """Project world points (N, J, 3) -> pixels (N, J, 2) and depth (N, J) in metres along the optical axis."""
    cam = world_to_camera(points, r, t)
    k = _check(k, (3, 3), "K")
    z = cam[..., 2]
    if np.any(z[np.isfinite(z)] <= 1e-6):
        raise TgtError("a point lies behind or on the camera plane")
    uv = cam[..., :2] / z[..., None]
    px = np.einsum("...ij,...kj->...ki", k[..., :2, :2], uv) + k[..., None, :2, 2]
    return px, z


def camera_to_project_axes(cam_points) -> np.ndarray:
    """Camera axes (x right, y down, z forward) -> project axes seen from the camera (x right, y up,
    z towards the camera)."""
    p = np.array(cam_points, dtype=np.float64, copy=True)
    p[..., 1:] *= -1.0
    return p


@dataclass(frozen=True)
class CameraRanges:
    """TED-like camera placement around a speaker facing +z (pelvis at the origin). Each field is a
    (low, high) range sampled uniformly."""

    distance_m: tuple[float, float] = (2.0, 5.0)  # eye to look-at point, horizontally
    height_m: tuple[float, float] = (0.2, 0.9)  # eye height above the pelvis
    target_height_m: tuple[float, float] = (0.25, 0.55)  # look-at point above the pelvis (chest)
    lateral_m: tuple[float, float] = (-0.4, 0.4)  # look-at point sideways: speaker off the image centre
    yaw_deg: tuple[float, float] = (-40.0, 40.0)  # camera azimuth around the speaker; 0 = straight in front
    roll_deg: tuple[float, float] = (-3.0, 3.0)
    focal_px: tuple[float, float] = (1000.0, 3000.0)  # at 1280x720

    def __post_init__(self):
        for f in fields(self):
            lo, hi = getattr(self, f.name)
            if hi < lo:
                raise TgtError(f"camera range {f.name}: high {hi} below low {lo}")
        if self.distance_m[0] <= 0.3 or self.focal_px[0] <= 0:
            raise TgtError("camera ranges: distance must exceed 0.3 m and focal length be positive")

    def as_dict(self) -> dict:
        return {f.name: list(getattr(self, f.name)) for f in fields(self)}


@dataclass(frozen=True)
class Cameras:
    r: np.ndarray  # (N, 3, 3)
    t: np.ndarray  # (N, 3)
    k: np.ndarray  # (N, 3, 3)

    def __len__(self) -> int:
        return len(self.r)

    def project(self, points) -> tuple[np.ndarray, np.ndarray]:
        return project(points, self.r, self.t, self.k)


def sample_cameras(rng: np.random.Generator, n: int, ranges: CameraRanges = CameraRanges()) -> Cameras:
    """n random TED-like cameras (one per pose)."""
    def u(lohi):
        return rng.uniform(lohi[0], lohi[1], size=n)

    dist, h, th, lat = u(ranges.distance_m), u(ranges.height_m), u(ranges.target_height_m), u(ranges.lateral_m)
    yaw, roll, f = np.radians(u(ranges.yaw_deg)), np.radians(u(ranges.roll_deg)), u(ranges.focal_px)
    target = np.stack([lat, th, np.zeros(n)], axis=-1)
    eye = target + np.stack([dist * np.sin(yaw), h - th, dist * np.cos(yaw)], axis=-1)
    r, t = look_at(eye, target, roll=roll)
    return Cameras(r=r, t=t, k=intrinsics(f))
