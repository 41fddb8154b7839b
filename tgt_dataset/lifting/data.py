"""Training and evaluation data for the lifter: 3D motion in, detector-like 2D out. Pure array functions
plus one reader of corpus artifacts.

Joints (canonical skeleton, tgt_dataset.skeletons.CANONICAL):
- inputs, 2D: the joints a detector gives, except the neck (the normalisation origin, always 0) and the spine
  (OpenPose has none: it is the mean of MidHip and Neck, so it carries nothing new);
- outputs, 3D: every canonical joint except the pelvis (the origin of root-relative poses, always 0).
"""

from __future__ import annotations

import logging
import warnings
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from tgt_dataset.errors import InputError, TgtError
from tgt_dataset.skeletons import CANONICAL, to_canonical

from .cameras import CameraRanges, camera_to_project_axes, sample_cameras, world_to_camera

log = logging.getLogger(__name__)

J = CANONICAL.index
N_CANON = CANONICAL.n_joints
INPUT_JOINTS = ("pelvis", "head", "nose", "l_shoulder", "l_elbow", "l_wrist", "r_shoulder", "r_elbow",
                "r_wrist", "l_hip", "r_hip")
OUTPUT_JOINTS = tuple(n for n in CANONICAL.joint_names if n != "pelvis")
LOWER_JOINTS = ("pelvis", "l_hip", "r_hip")  # out of frame in most TED shots
FACE_JOINTS = ("head", "nose")  # head comes from both ears and is often missing
IN_IDX = np.array([J(n) for n in INPUT_JOINTS])
OUT_IDX = np.array([J(n) for n in OUTPUT_JOINTS])
LOWER_IDX = np.array([J(n) for n in LOWER_JOINTS])
FACE_IDX = np.array([J(n) for n in FACE_JOINTS])
SWAP_PAIRS = [(J("l_elbow"), J("r_elbow")), (J("l_wrist"), J("r_wrist"))]


# -- 3D motion ---------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class MotionClip:
    """Root-relative canonical 3D (T, 13, 3) in project axes; `measured` (T, 13) is False where a joint was
    missing or derived from others (not a measurement, so never scored)."""

    name: str
    group: str  # speaker or file: the unit of the train/val split
    positions: np.ndarray
    measured: np.ndarray
    fps: float


def complete_canonical(positions: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Fill the joints the 2D normaliser and the root need when a rig lacks them (e.g. a BVH without a
    neck): pelvis = mean of hips, neck = mean of shoulders, spine = mean of pelvis and neck.
    Returns (positions, measured) with measured False for filled and still-missing joints."""
    p = np.array(positions, dtype=np.float64, copy=True)
    if p.ndim != 3 or p.shape[1] != N_CANON:
        raise TgtError(f"canonical positions must be (frames, {N_CANON}, D), got {p.shape}")
    measured = ~np.isnan(p).any(-1)
    for joint, parts in (("pelvis", ("l_hip", "r_hip")), ("neck", ("l_shoulder", "r_shoulder")),
                         ("spine", ("pelvis", "neck"))):
        gap = np.isnan(p[:, J(joint)]).any(-1)
        p[gap, J(joint)] = 0.5 * (p[gap, J(parts[0])] + p[gap, J(parts[1])])
    return p, measured


def hip_centre_root(positions: np.ndarray) -> np.ndarray:
    """The root (pelvis) is the midpoint of the hips wherever both are known, as OpenPose's MidHip (the
    detector joint the lifter sees as the pelvis) is defined. Rigs put their own root elsewhere (Kinect's
    spineBase lies 3-4 cm behind the hip joints, a Blender rig's 10 cm above them): no 2D shows that offset,
    so a root taken from the rig would count a convention as depth error."""
    p = np.array(positions, dtype=np.float64, copy=True)
    mid = 0.5 * (p[:, J("l_hip")] + p[:, J("r_hip")])
    have = ~np.isnan(mid).any(-1)
    p[have, J("pelvis")] = mid[have]
    return p


def face_forward(positions: np.ndarray) -> np.ndarray:
    """Turn each frame about the vertical so the body faces +z: the mean of the shoulder and hip left-right
    vectors, projected on the floor, is made +x. Keeps cameras TED-like (frontal) whatever way a mocap actor
    walked."""
    p = np.asarray(positions, dtype=np.float64)
    across = np.nan_to_num(p[:, J("l_shoulder")] - p[:, J("r_shoulder")]) + \
        np.nan_to_num(p[:, J("l_hip")] - p[:, J("r_hip")])
    ang = np.arctan2(across[:, 2], across[:, 0])  # angle of `across` from +x towards +z
    c, s = np.cos(ang), np.sin(ang)
    # Rotation about +y by `ang` maps (cos a, 0, sin a) onto +x.
    rot = np.zeros((len(p), 3, 3))
    rot[:, 0, 0], rot[:, 0, 2], rot[:, 1, 1], rot[:, 2, 0], rot[:, 2, 2] = c, s, 1.0, -s, c
    return np.einsum("tij,tkj->tki", rot, p)


def prepare_clip(name: str, group: str, positions: np.ndarray, fps: float, skeleton: str = "canonical",
                 space: str = "root_rel_m", scored: np.ndarray | None = None) -> MotionClip:
    """Any 3D pose stream -> a root-relative, forward-facing canonical clip. `scored` (T, 13) optionally
    narrows which canonical joints count as measurements (e.g. Kinect's tracked, not inferred, joints)."""
    if space == "image_px":
        raise TgtError(f"{name}: a 3D stream is needed, got image_px")
    p = positions if skeleton == "canonical" else to_canonical(positions, skeleton)
    p, measured = complete_canonical(p)
    if scored is not None:
        measured &= np.asarray(scored, dtype=bool)
    p = hip_centre_root(p)
    keep = ~np.isnan(p[:, [J("pelvis"), J("neck"), J("l_shoulder"), J("r_shoulder")]]).any(axis=(1, 2))
    p, measured = p[keep], measured[keep]
    p = p - p[:, J("pelvis"):J("pelvis") + 1]
    p = face_forward(p)
    return MotionClip(name=name, group=group, positions=p.astype(np.float32), measured=measured, fps=float(fps))


def read_motion_corpus(path, stream: str = "3d", group_by: str = "speaker") -> list[MotionClip]:
    """Every segment of a corpus artifact with a 3D stream, as clips grouped by speaker or video."""
    from tgt_dataset.corpus import read_corpus

    if group_by not in ("speaker", "video", "segment"):
        raise TgtError(f"group_by must be speaker, video or segment, got {group_by!r}")
    corpus = read_corpus(path)
    clips = []
    for seg in corpus.segments():
        if not corpus.has_poses(seg.id) or stream not in corpus.streams(seg.id):
            continue
        seq = corpus.pose(seg.id, stream)
        if seq.dims != 3:
            raise InputError(corpus.path / f"poses/{seg.id}.npz", f"stream {stream!r} is not 3D ({seq.dims}D)")
        group = {"speaker": seg.speaker, "video": seg.video, "segment": seg.id}[group_by]
        clip = prepare_clip(seg.id, f"{Path(path).name}/{group}", seq.positions, seq.fps, seq.skeleton, seq.space)
        if len(clip.positions):
            clips.append(clip)
    if not clips:
        raise InputError(path, f"no segment has a 3D pose stream {stream!r}")
    return clips


def split_clips(clips: list[MotionClip], val_fraction: float, seed: int) -> tuple[list, list]:
    """Split by group (speaker or file), never by frame: about val_fraction of the groups go to validation
    (at least one, when there are two or more groups; with one group, its last 20% of frames)."""
    groups = sorted({c.group for c in clips})
    if len(groups) == 1:
        log.warning("one speaker/file only: validating on the last 20%% of each clip's frames")
        train, val = [], []
        for c in clips:
            cut = int(len(c.positions) * 0.8)
            train.append(_slice(c, slice(0, cut)))
            val.append(_slice(c, slice(cut, None)))
        return train, [v for v in val if len(v.positions)]
    rng = np.random.default_rng(seed)
    n_val = min(len(groups) - 1, max(1, int(round(val_fraction * len(groups)))))
    val_groups = set(rng.permutation(groups)[:n_val].tolist())
    return [c for c in clips if c.group not in val_groups], [c for c in clips if c.group in val_groups]


def _slice(c: MotionClip, s: slice) -> MotionClip:
    return MotionClip(c.name, c.group, c.positions[s], c.measured[s], c.fps)


def pool_frames(clips: list[MotionClip], max_fps: float | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Stack clip frames (N, 13, 3) and measured masks; high-rate mocap is thinned to about max_fps since
    neighbouring frames at 120 fps add nothing but time."""
    ps, ms = [], []
    for c in clips:
        step = max(1, int(round(c.fps / max_fps))) if max_fps else 1
        ps.append(c.positions[::step])
        ms.append(c.measured[::step])
    if not ps:
        raise TgtError("no frames to train or evaluate on")
    return np.concatenate(ps), np.concatenate(ms)


# -- 2D through virtual cameras ---------------------------------------------------------------------------
@dataclass(frozen=True)
class Noise:
    """Detector-like corruption of projected 2D."""

    jitter_px: float = 3.0  # per-pose Gaussian sigma drawn from U(0, jitter_px)
    drop_prob: float = 0.05  # each joint missing
    face_drop_prob: float = 0.25  # head (needs both ears) and nose missing, each
    swap_prob: float = 0.02  # left/right elbows and wrists exchanged
    upper_body_prob: float = 0.3  # legs out of frame: pelvis and hips missing

    def __post_init__(self):
        for k in ("drop_prob", "face_drop_prob", "swap_prob", "upper_body_prob"):
            if not 0.0 <= getattr(self, k) <= 1.0:
                raise TgtError(f"noise {k} must be in [0, 1], got {getattr(self, k)}")


NO_NOISE = Noise(0.0, 0.0, 0.0, 0.0, 0.0)


@dataclass
class Views:
    """Poses seen through cameras: 2D (N, 13, 2) px with NaN for missing, 3D targets (N, 13, 3) root-relative
    in the camera's project axes, and which target joints are scorable."""

    uv: np.ndarray
    target: np.ndarray
    measured: np.ndarray
    extras: dict = field(default_factory=dict)


def make_views(poses: np.ndarray, measured: np.ndarray, rng: np.random.Generator,
               ranges: CameraRanges = CameraRanges(), noise: Noise = NO_NOISE) -> Views:
    """Project each root-relative pose through its own random camera and corrupt the 2D like a detector."""
    cams = sample_cameras(rng, len(poses), ranges)
    uv, _ = cams.project(poses)
    cam = world_to_camera(poses, cams.r, cams.t)
    target = camera_to_project_axes(cam - cam[:, J("pelvis"):J("pelvis") + 1])
    uv = detector_2d(uv, rng, noise)
    return Views(uv=uv.astype(np.float32), target=target.astype(np.float32), measured=measured.copy())


def detector_2d(uv: np.ndarray, rng: np.random.Generator, noise: Noise) -> np.ndarray:
    """Make exact projections (N, 13, 2) look like OpenPose mapped to canonical: jitter, dropped joints,
    occasional left/right swaps, legs out of frame; spine rebuilt as mean(pelvis, neck) like OpenPose's map."""
    uv = np.array(uv, dtype=np.float64, copy=True)
    n = len(uv)
    if noise.jitter_px > 0:
        sigma = rng.uniform(0.0, noise.jitter_px, size=(n, 1, 1))
        uv += rng.normal(size=uv.shape) * sigma
    if noise.swap_prob > 0:
        swap = rng.random(n) < noise.swap_prob
        for a, b in SWAP_PAIRS:
            uv[swap, a], uv[swap, b] = uv[swap, b].copy(), uv[swap, a].copy()
    drop = rng.random(uv.shape[:2]) < noise.drop_prob
    drop[:, FACE_IDX] |= rng.random((n, len(FACE_IDX))) < noise.face_drop_prob
    # The normaliser's references are never dropped: at lift time they are filled in time, or the frame is lost.
    drop[:, [J("neck"), J("l_shoulder"), J("r_shoulder")]] = False
    drop[np.ix_(rng.random(n) < noise.upper_body_prob, LOWER_IDX)] = True
    uv[drop] = np.nan
    uv[:, J("spine")] = 0.5 * (uv[:, J("pelvis")] + uv[:, J("neck")])
    return uv


# -- normalisation ----------------------------------------------------------------------------------------
def normalise_2d(uv: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Neck origin, unit mean neck-to-shoulder length, per frame (the authors' port). uv (N, 13, 2) ->
    (normalised, origin (N, 2), scale (N,)). A missing neck is taken as the shoulders' midpoint."""
    uv = np.asarray(uv, dtype=np.float64)
    neck = uv[:, J("neck")]
    mid = 0.5 * (uv[:, J("l_shoulder")] + uv[:, J("r_shoulder")])
    neck = np.where(np.isnan(neck), mid, neck)
    d = np.stack([np.linalg.norm(uv[:, J(s)] - neck, axis=-1) for s in ("l_shoulder", "r_shoulder")], -1)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)  # frames without shoulders are reported just below
        scale = np.nanmean(np.where(d > 1e-6, d, np.nan), axis=-1) if d.size else np.zeros(0)
    bad = ~np.isfinite(scale)
    if bad.any():
        raise TgtError(f"{int(bad.sum())} pose(s) have no neck-to-shoulder length (both shoulders missing)")
    return (uv - neck[:, None]) / scale[:, None, None], neck, scale


@dataclass(frozen=True)
class Standardiser:
    """z-scores of network inputs and outputs, computed on training data and saved with the weights."""

    in_mean: np.ndarray
    in_std: np.ndarray
    out_mean: np.ndarray
    out_std: np.ndarray

    @classmethod
    def fit(cls, x: np.ndarray, y: np.ndarray) -> "Standardiser":
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", RuntimeWarning)  # all-missing columns are handled below
            im, isd = np.nanmean(x, 0), np.nanstd(x, 0)
            om, osd = np.nanmean(y, 0), np.nanstd(y, 0)
        if np.isnan(im).all() or np.isnan(om).all():
            raise TgtError("no lifter input or output values to standardise (every joint missing)")
        # A joint the training data never has (e.g. the nose in Kinect captures) stays constant: mean 0, std 1.
        im, isd = np.nan_to_num(im), np.where(np.isnan(isd), 1.0, isd)
        om, osd = np.nan_to_num(om), np.where(np.isnan(osd), 1.0, osd)
        return cls(im, np.maximum(isd, 1e-3), om, np.maximum(osd, 1e-4))

    def as_dict(self) -> dict:
        return {k: getattr(self, k).astype(float).tolist() for k in ("in_mean", "in_std", "out_mean", "out_std")}

    @classmethod
    def from_dict(cls, d: dict) -> "Standardiser":
        return cls(*(np.asarray(d[k], dtype=np.float64) for k in ("in_mean", "in_std", "out_mean", "out_std")))

    def inputs(self, x: np.ndarray) -> np.ndarray:
        """z-scored inputs; missing values become 0, the training mean (mean-pose fill)."""
        z = (x - self.in_mean) / self.in_std
        return np.nan_to_num(z, nan=0.0).astype(np.float32)

    def outputs(self, y: np.ndarray) -> np.ndarray:
        return ((y - self.out_mean) / self.out_std).astype(np.float32)

    def decode(self, z: np.ndarray) -> np.ndarray:
        return z * self.out_std + self.out_mean


def network_inputs(uv: np.ndarray) -> np.ndarray:
    """(N, 13, 2) px -> (N, 2 * len(INPUT_JOINTS)) normalised, NaN where missing."""
    norm, _, _ = normalise_2d(uv)
    return norm[:, IN_IDX].reshape(len(uv), -1)


def network_targets(target: np.ndarray) -> np.ndarray:
    """(N, 13, 3) root-relative -> (N, 3 * len(OUTPUT_JOINTS))."""
    return np.asarray(target)[:, OUT_IDX].reshape(len(target), -1)


def full_pose(flat: np.ndarray) -> np.ndarray:
    """(N, 3 * len(OUTPUT_JOINTS)) -> (N, 13, 3) with the pelvis at the origin."""
    out = np.zeros((len(flat), N_CANON, 3), dtype=np.float64)
    out[:, OUT_IDX] = np.asarray(flat).reshape(len(flat), len(OUT_IDX), 3)
    return out


def metres_per_unit(uv: np.ndarray, mean_pose: np.ndarray, scale: str = "shoulders") -> np.ndarray:
    """Metres per normalised 2D unit (one neck-to-shoulder length in the image), per frame.
    - "shoulders": the mean pose's neck-to-shoulder length (the normaliser's own unit);
    - "longest": also the trunk: foreshortening only ever shortens a 2D length, and the shoulders shorten
      when the speaker turns (yaw), the trunk (neck to pelvis) when they lean; so of the two length ratios
      (2D length / mean-pose length) the larger is the better px-per-metre estimate. Frames without a 2D
      pelvis (upper-body mode) fall back to the shoulders."""
    return _metres_per_unit(normalise_2d(uv)[0], mean_pose, scale)


def _metres_per_unit(norm: np.ndarray, mean_pose: np.ndarray, scale: str) -> np.ndarray:
    """`metres_per_unit` from the already normalised 2D (N, 13, 2)."""
    mean_pose = np.asarray(mean_pose, dtype=np.float64)
    unit = np.mean([np.linalg.norm(mean_pose[J(s)] - mean_pose[J("neck")]) for s in ("l_shoulder", "r_shoulder")])
    if scale == "shoulders":
        return np.full(len(norm), unit)
    if scale != "longest":
        raise TgtError(f"scale must be 'shoulders' or 'longest', got {scale!r}")
    trunk_2d = np.linalg.norm(norm[:, J("pelvis")], axis=-1)  # the neck is the origin: in shoulder units
    trunk_m = np.linalg.norm(mean_pose[J("pelvis")] - mean_pose[J("neck")])
    # shoulder ratio = 1 / unit, trunk ratio = trunk_2d / trunk_m (2D units per metre): take the larger
    with np.errstate(divide="ignore", invalid="ignore"):  # no 2D pelvis (NaN) or a zero trunk: the shoulders
        per_unit_trunk = trunk_m / trunk_2d
    return np.where(np.isfinite(per_unit_trunk) & (per_unit_trunk < unit), per_unit_trunk, unit)


def backproject_2d(uv: np.ndarray, mean_pose: np.ndarray, scale: str = "shoulders") -> np.ndarray:
    """The "2D + mean depth" pose: x, y from the 2D (neck-centred, in metres by `metres_per_unit`), z from
    the mean pose; joints missing in 2D from the mean pose. uv (N, 13, 2) px, mean_pose (13, 3)
    root-relative -> (N, 13, 3) root-relative in camera-aligned project axes."""
    norm, _, _ = normalise_2d(uv)
    mean_pose = np.asarray(mean_pose, dtype=np.float64)
    unit = _metres_per_unit(norm, mean_pose, scale)
    xy = np.stack([norm[..., 0], -norm[..., 1]], -1) * unit[:, None, None]  # neck-relative metres, y up
    rel = np.broadcast_to(mean_pose - mean_pose[J("neck")], (len(uv), N_CANON, 3)).copy()
    have = np.isfinite(xy).all(-1)
    rel[..., :2] = np.where(have[..., None], xy, rel[..., :2])
    rel[:, J("spine"), :2] = 0.5 * (rel[:, J("pelvis"), :2] + rel[:, J("neck"), :2])
    return rel - rel[:, J("pelvis"):J("pelvis") + 1]


def keep_2d_xy(pose: np.ndarray, uv: np.ndarray, mean_pose: np.ndarray, scale: str = "longest") -> np.ndarray:
    """Replace the lifted x, y of every joint seen in 2D by its 2D position (neck-relative, scaled as in
    `backproject_2d`), keeping the lifted depth: the network then decides depth only. The neck is placed
    where the 2D pelvis puts it, or where the network put it when the 2D has no pelvis."""
    pose = np.array(pose, dtype=np.float64, copy=True)
    base = backproject_2d(uv, mean_pose, scale)
    seen = np.isfinite(np.asarray(uv, dtype=np.float64)).all(-1)
    seen[:, J("pelvis")] = False  # the origin either way
    seen[:, J("spine")] = False  # not a detector joint: rebuilt from pelvis and neck, a rough guess
    neck = np.where(seen[:, J("neck"), None] & np.isfinite(np.asarray(uv)[:, J("pelvis")]).all(-1)[:, None],
                    base[:, J("neck"), :2], pose[:, J("neck"), :2])
    xy = neck[:, None] + base[..., :2] - base[:, J("neck"):J("neck") + 1, :2]
    pose[..., :2] = np.where(seen[..., None], xy, pose[..., :2])
    return pose


def upper_body_mode(uv: np.ndarray, confidence: np.ndarray | None, threshold: float = 0.5) -> tuple[np.ndarray, bool]:
    """Legs out of frame: when the mean confidence of pelvis and hips over the clip is below threshold (or
    they are mostly missing), drop them so the network fills them from the mean pose."""
    uv = np.array(uv, dtype=np.float64, copy=True)
    if confidence is not None:
        conf = np.where(np.isnan(uv[:, LOWER_IDX]).any(-1), 0.0, confidence[:, LOWER_IDX])
        low = float(np.mean(conf)) < threshold
    else:
        low = float(np.mean(np.isnan(uv[:, LOWER_IDX]).any(-1))) > 0.5
    if low:
        uv[:, LOWER_IDX] = np.nan
        uv[:, J("spine")] = np.nan
    return uv, low
