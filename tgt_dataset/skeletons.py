"""Skeleton registry and joint maps.

Coordinate convention (one for the whole project, see docs/data-model.md):
metres, right-handed, +y up, +x the speaker's left, +z the speaker's forward (towards the camera).
Image space (`image_px`) is pixels with +x right and +y down, origin top-left, as detectors write it.

Every skeleton maps onto the canonical upper body; a canonical joint is the mean of one or more source joints
(e.g. OpenPose has no spine joint, so spine = mean(MidHip, Neck)). Missing source joints stay NaN.
A BVH rig's joints are matched onto the canonical ones by name in ingest/bvh_names.py.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .errors import TgtError


@dataclass(frozen=True)
class Skeleton:
    name: str
    joint_names: tuple[str, ...]
    parents: tuple[int, ...]
    # canonical joint name -> source joint names averaged to make it
    to_canonical: dict[str, tuple[str, ...]] = field(default_factory=dict)

    @property
    def n_joints(self) -> int:
        return len(self.joint_names)

    def index(self, name: str) -> int:
        try:
            return self.joint_names.index(name)
        except ValueError:
            raise TgtError(f"skeleton {self.name!r} has no joint {name!r}; joints: {', '.join(self.joint_names)}")

    @property
    def mirror_pairs(self) -> list[tuple[int, int]]:
        """Left/right joint pairs, found by name (l_/r_, L/R suffix, Left/Right prefix)."""
        pairs = []
        names = self.joint_names
        for i, n in enumerate(names):
            for a, b in (("l_", "r_"), ("L", "R"), ("Left", "Right"), ("left", "right")):
                cand = None
                if n.startswith(a):
                    cand = b + n[len(a):]
                elif n.endswith(a) and len(a) == 1:
                    cand = n[:-1] + b
                if cand and cand in names:
                    pairs.append((i, names.index(cand)))
                    break
        return pairs


CANONICAL = Skeleton(
    name="canonical",
    joint_names=("pelvis", "spine", "neck", "head", "nose", "l_shoulder", "l_elbow", "l_wrist",
                 "r_shoulder", "r_elbow", "r_wrist", "l_hip", "r_hip"),
    parents=(-1, 0, 1, 2, 2, 2, 5, 6, 2, 8, 9, 0, 0),
)
CANONICAL_BONES = [(p, c) for c, p in enumerate(CANONICAL.parents) if p >= 0]

_BODY25_NAMES = ("Nose", "Neck", "RShoulder", "RElbow", "RWrist", "LShoulder", "LElbow", "LWrist", "MidHip",
                 "RHip", "RKnee", "RAnkle", "LHip", "LKnee", "LAnkle", "REye", "LEye", "REar", "LEar",
                 "LBigToe", "LSmallToe", "LHeel", "RBigToe", "RSmallToe", "RHeel")
_BODY25_PARENTS = (1, -1, 1, 2, 3, 1, 5, 6, 1, 8, 9, 10, 8, 12, 13, 0, 0, 15, 16, 14, 19, 14, 11, 22, 11)
_COCO18_NAMES = ("Nose", "Neck", "RShoulder", "RElbow", "RWrist", "LShoulder", "LElbow", "LWrist", "RHip",
                 "RKnee", "RAnkle", "LHip", "LKnee", "LAnkle", "REye", "LEye", "REar", "LEar")
_COCO18_PARENTS = (1, -1, 1, 2, 3, 1, 5, 6, 1, 8, 9, 1, 11, 12, 0, 0, 14, 15)
_OPENPOSE_TO_CANONICAL = {
    "pelvis": ("RHip", "LHip"), "spine": ("RHip", "LHip", "Neck", "Neck"), "neck": ("Neck",),
    "head": ("REar", "LEar"), "nose": ("Nose",),
    "l_shoulder": ("LShoulder",), "l_elbow": ("LElbow",), "l_wrist": ("LWrist",),
    "r_shoulder": ("RShoulder",), "r_elbow": ("RElbow",), "r_wrist": ("RWrist",),
    "l_hip": ("LHip",), "r_hip": ("RHip",),
}
_BODY25_TO_CANONICAL = dict(_OPENPOSE_TO_CANONICAL, pelvis=("MidHip",), spine=("MidHip", "Neck"))
# OpenPose's BODY_25B (poseParameters.cpp): the 17 MS-COCO points, then UpperNeck, HeadTop and the feet. It has
# no neck between the shoulders (UpperNeck sits under the chin) and no mid-hip: both are derived means.
_BODY25B_NAMES = ("Nose", "LEye", "REye", "LEar", "REar", "LShoulder", "RShoulder", "LElbow", "RElbow", "LWrist",
                  "RWrist", "LHip", "RHip", "LKnee", "RKnee", "LAnkle", "RAnkle", "UpperNeck", "HeadTop",
                  "LBigToe", "LSmallToe", "LHeel", "RBigToe", "RSmallToe", "RHeel")
_BODY25B_PARENTS = (17, 0, 0, 1, 2, 17, 17, 5, 6, 7, 8, 5, 6, 11, 12, 13, 14, -1, 17, 15, 19, 15, 16, 22, 16)
_BODY25B_TO_CANONICAL = dict(_OPENPOSE_TO_CANONICAL, neck=("LShoulder", "RShoulder"),
                             spine=("LHip", "RHip", "LShoulder", "RShoulder"))

_KINECT_NAMES = ("spineBase", "spineMid", "neck", "head", "shoulderL", "elbowL", "wristL", "handL",
                 "shoulderR", "elbowR", "wristR", "handR", "hipL", "kneeL", "ankleL", "footL", "hipR", "kneeR",
                 "ankleR", "footR", "spineShoulder", "handTipL", "thumbL", "handTipR", "thumbR")
_KINECT_PARENTS = (-1, 0, 20, 2, 20, 4, 5, 6, 20, 8, 9, 10, 0, 12, 13, 14, 0, 16, 17, 18, 1, 7, 6, 11, 10)
_KINECT_TO_CANONICAL = {
    "pelvis": ("spineBase",), "spine": ("spineMid",), "neck": ("spineShoulder",), "head": ("head",),
    "l_shoulder": ("shoulderL",), "l_elbow": ("elbowL",), "l_wrist": ("wristL",),
    "r_shoulder": ("shoulderR",), "r_elbow": ("elbowR",), "r_wrist": ("wristR",),
    "l_hip": ("hipL",), "r_hip": ("hipR",),
}
_H36M_NAMES = ("Hip", "RHip", "RKnee", "RFoot", "LHip", "LKnee", "LFoot", "Spine", "Thorax", "Neck/Nose",
               "Head", "LShoulder", "LElbow", "LWrist", "RShoulder", "RElbow", "RWrist")
_H36M_PARENTS = (-1, 0, 1, 2, 0, 4, 5, 0, 7, 8, 9, 8, 11, 12, 8, 14, 15)
_H36M_TO_CANONICAL = {
    "pelvis": ("Hip",), "spine": ("Spine",), "neck": ("Thorax",), "head": ("Head",), "nose": ("Neck/Nose",),
    "l_shoulder": ("LShoulder",), "l_elbow": ("LElbow",), "l_wrist": ("LWrist",),
    "r_shoulder": ("RShoulder",), "r_elbow": ("RElbow",), "r_wrist": ("RWrist",),
    "l_hip": ("LHip",), "r_hip": ("RHip",),
}
_PANOPTIC_NAMES = ("Neck", "Nose", "BodyCenter", "LShoulder", "LElbow", "LWrist", "LHip", "LKnee", "LAnkle",
                   "RShoulder", "RElbow", "RWrist", "RHip", "RKnee", "RAnkle")
_PANOPTIC_PARENTS = (-1, 0, 0, 0, 3, 4, 2, 6, 7, 0, 9, 10, 2, 12, 13)
_PANOPTIC_TO_CANONICAL = {
    "pelvis": ("BodyCenter",), "spine": ("BodyCenter", "Neck"), "neck": ("Neck",), "nose": ("Nose",),
    "l_shoulder": ("LShoulder",), "l_elbow": ("LElbow",), "l_wrist": ("LWrist",),
    "r_shoulder": ("RShoulder",), "r_elbow": ("RElbow",), "r_wrist": ("RWrist",),
    "l_hip": ("LHip",), "r_hip": ("RHip",),
}
# Yoon's TED pickles keep 8 OpenPose joints per frame.
_YOON8_NAMES = ("Nose", "Neck", "RShoulder", "RElbow", "RWrist", "LShoulder", "LElbow", "LWrist")
_YOON8_TO_CANONICAL = {k: v for k, v in _OPENPOSE_TO_CANONICAL.items() if all(s in _YOON8_NAMES for s in v)}

_REGISTRY: dict[str, Skeleton] = {
    s.name: s for s in (
        CANONICAL,
        Skeleton("openpose_body25", _BODY25_NAMES, _BODY25_PARENTS, _BODY25_TO_CANONICAL),
        Skeleton("openpose_coco18", _COCO18_NAMES, _COCO18_PARENTS, _OPENPOSE_TO_CANONICAL),
        Skeleton("openpose_body25b", _BODY25B_NAMES, _BODY25B_PARENTS, _BODY25B_TO_CANONICAL),
        Skeleton("kinect_v2", _KINECT_NAMES, _KINECT_PARENTS, _KINECT_TO_CANONICAL),
        Skeleton("h36m_17", _H36M_NAMES, _H36M_PARENTS, _H36M_TO_CANONICAL),
        Skeleton("panoptic_15", _PANOPTIC_NAMES, _PANOPTIC_PARENTS, _PANOPTIC_TO_CANONICAL),
        Skeleton("yoon_8", _YOON8_NAMES, (1, -1, 1, 2, 3, 1, 5, 6), _YOON8_TO_CANONICAL),
    )
}
_REGISTRY["canonical"] = Skeleton(CANONICAL.name, CANONICAL.joint_names, CANONICAL.parents,
                                  {n: (n,) for n in CANONICAL.joint_names})


def get_skeleton(name: str) -> Skeleton:
    try:
        return _REGISTRY[name]
    except KeyError:
        raise TgtError(f"unknown skeleton {name!r}; known: {', '.join(sorted(_REGISTRY))}")


def skeleton_names() -> list[str]:
    return sorted(_REGISTRY)


def register_skeleton(skeleton: Skeleton) -> None:
    """Add a skeleton built at run time (e.g. from a BVH hierarchy)."""
    _REGISTRY[skeleton.name] = skeleton


def canonical_map_matrix(src: Skeleton) -> np.ndarray:
    """(13, J_src) averaging matrix: canonical = M @ source (rows with no source are all zero)."""
    m = np.zeros((CANONICAL.n_joints, src.n_joints), dtype=np.float32)
    for ci, cname in enumerate(CANONICAL.joint_names):
        sources = src.to_canonical.get(cname, ())
        for s in sources:
            m[ci, src.index(s)] += 1.0 / len(sources)
    return m


def to_canonical(positions: np.ndarray, src_name: str) -> np.ndarray:
    """Map (T, J_src, D) positions to (T, 13, D) canonical; NaN in any source joint gives NaN."""
    src = get_skeleton(src_name)
    if positions.shape[-2] != src.n_joints:
        raise TgtError(f"positions have {positions.shape[-2]} joints but skeleton {src_name!r} has {src.n_joints}")
    m = canonical_map_matrix(src)
    pos = positions.astype(np.float32)
    nan = np.isnan(pos).any(axis=-1)  # (T, J)
    out = np.einsum("cj,tjd->tcd", m, np.nan_to_num(pos))
    # A canonical joint is missing where any of its sources is missing (0 * NaN must not leak elsewhere).
    out[np.einsum("cj,tj->tc", (m > 0).astype(np.float32), nan.astype(np.float32)) > 0] = np.nan
    out[:, m.sum(axis=1) == 0] = np.nan
    return out.astype(np.float32)


def map_positions(positions: np.ndarray, src_name: str, dst_name: str) -> np.ndarray:
    """Map between skeletons through the canonical body (only canonical is supported as a target for now,
    plus canonical -> kinect_v2 for LabanEditor export)."""
    if dst_name == "canonical":
        return to_canonical(positions, src_name)
    if src_name == "canonical" and dst_name == "kinect_v2":
        return canonical_to_kinect(positions)
    raise TgtError(f"no joint map from {src_name!r} to {dst_name!r}; map to 'canonical' first")


# Kinect joints canonical_to_kinect derives rather than copies, each with the canonical joints it is made from;
# KINECT_SOURCES adds the copied ones: together, what each Kinect joint depends on (its tracking state).
KINECT_DERIVED = {"neck": ("neck", "head"),
                  **{f"{k}{side}": (f"{s}_wrist", f"{s}_elbow") for side, s in (("L", "l"), ("R", "r"))
                     for k in ("hand", "handTip", "thumb")}}
KINECT_SOURCES = {**{kname: (canon,) for canon, (kname,) in _KINECT_TO_CANONICAL.items()}, **KINECT_DERIVED}


def canonical_to_kinect(positions: np.ndarray) -> np.ndarray:
    """(T, 13, 3) canonical -> (T, 25, 3) Kinect v2 order, in Kinect camera axes (x to the speaker's right,
    z away from the camera, i.e. x and z flipped). Head gets the head joint (not the nose: the authors'
    converter put the nose in both neck and head, which we do not repeat). Hands and feet without a source are
    extrapolated from the forearm (hands) or left NaN (legs)."""
    c = CANONICAL.index
    t = positions.shape[0]
    k = np.full((t, 25, 3), np.nan, dtype=np.float32)
    kn = get_skeleton("kinect_v2").index
    for canon, (kname,) in _KINECT_TO_CANONICAL.items():
        k[:, kn(kname)] = positions[:, c(canon)]
    # Kinect's neck joint sits between spineShoulder and head.
    head = positions[:, c("head")]
    head = np.where(np.isnan(head), positions[:, c("nose")], head)
    k[:, kn("head")] = head
    k[:, kn("neck")] = 0.5 * (positions[:, c("neck")] + head)
    for side, s in (("L", "l"), ("R", "r")):
        wrist, elbow = positions[:, c(f"{s}_wrist")], positions[:, c(f"{s}_elbow")]
        k[:, kn(f"hand{side}")] = wrist + 0.1 * (wrist - elbow)
        k[:, kn(f"handTip{side}")] = wrist + 0.25 * (wrist - elbow)
        k[:, kn(f"thumb{side}")] = wrist + 0.15 * (wrist - elbow)
    return flip_kinect_axes(k)


def flip_kinect_axes(positions: np.ndarray) -> np.ndarray:
    """Kinect camera space (x towards the sensor's left, z away from the sensor) <-> project axes for a
    speaker facing the sensor: flip x and z (a half turn about y, its own inverse). float32 copy."""
    out = positions.astype(np.float32).copy()
    out[..., 0] *= -1
    out[..., 2] *= -1
    return out
