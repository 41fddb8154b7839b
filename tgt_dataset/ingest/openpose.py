"""OpenPose JSON folders (algorithms.md §1.3): one file per frame, several people per frame.

`read_openpose_folder` reads a video's frames, follows the main speaker (`track_speaker`) and returns the
body (BODY_25 or COCO-18), face (70) and hands (2 x 21) of that person, with NaN where OpenPose wrote
`0, 0, 0` (a missing joint is never a position). Frame numbers come from the file names
(`<name>_000000000012_keypoints.json`); numbers absent from the folder are frames where nobody was written.
"""

from __future__ import annotations

import json
import re
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from tgt_dataset.errors import InputError
from tgt_dataset.skeletons import Skeleton, get_skeleton, register_skeleton, skeleton_names

BODY_SKELETONS = {25: "openpose_body25", 18: "openpose_coco18"}
FACE_SKELETON = "openpose_face70"
HANDS_SKELETON = "openpose_hands42"
_PARTS = {"face": "face_keypoints_2d", "hand_left": "hand_left_keypoints_2d", "hand_right": "hand_right_keypoints_2d"}
# Joints that decide who the speaker is (names common to BODY_25 and COCO-18).
UPPER_NAMES = ("Nose", "Neck", "RShoulder", "RElbow", "RWrist", "LShoulder", "LElbow", "LWrist")
_FRAME_RE = re.compile(r"(\d+)(?=\D*$)")


def _register_extra_skeletons() -> None:
    if FACE_SKELETON not in skeleton_names():
        # OpenPose's face model: jaw 0-16, brows 17-26, nose 27-35, eyes 36-47, lips 48-67, pupils 68-69.
        names = tuple(f"face_{i}" for i in range(70))
        parents = tuple(-1 if i in (0, 17, 22, 27, 31, 36, 42, 48, 60, 68, 69) else i - 1 for i in range(70))
        register_skeleton(Skeleton(FACE_SKELETON, names, parents))
    if HANDS_SKELETON not in skeleton_names():
        # Each hand: wrist 0, then four joints per finger (thumb 1-4 ... little 17-20) chained from the wrist.
        names, parents = [], []
        for side, off in (("l", 0), ("r", 21)):
            for i in range(21):
                names.append(f"{side}_hand_{i}")
                parents.append(-1 if i == 0 else off + (0 if i % 4 == 1 else i - 1))
        register_skeleton(Skeleton(HANDS_SKELETON, tuple(names), tuple(parents)))


_register_extra_skeletons()


@dataclass(frozen=True, eq=False)
class OpenPoseVideo:
    """The main speaker of one video. Arrays are (T, J, 2) pixels with NaN where missing, (T, J) confidence."""

    name: str
    frame_numbers: np.ndarray  # (T,) int: frame number of each row (rows cover first..last number)
    skeleton: str
    body: np.ndarray
    body_conf: np.ndarray
    n_people: np.ndarray  # (T,) people OpenPose found in each frame
    present: np.ndarray  # (T,) bool: a JSON file exists for the frame
    face: np.ndarray | None = None  # (T, 70, 2)
    face_conf: np.ndarray | None = None
    hands: np.ndarray | None = None  # (T, 42, 2): left hand 0-20, right hand 21-41
    hands_conf: np.ndarray | None = None

    @property
    def n_frames(self) -> int:
        return int(self.body.shape[0])


def frame_number(path: Path) -> int | None:
    """The frame number in an OpenPose file name (the last digit run), or None."""
    m = _FRAME_RE.search(path.name.removesuffix(".json").removesuffix("_keypoints"))
    return int(m.group(1)) if m else None


def list_frame_files(folder) -> list[tuple[int, Path]]:
    """(frame number, path) of every `*.json` in a folder, sorted by frame number."""
    folder = Path(folder)
    if not folder.is_dir():
        raise InputError(folder, "expected a folder of OpenPose JSON files (one per frame)")
    out = []
    for p in folder.glob("*.json"):
        n = frame_number(p)
        if n is None:
            raise InputError(p, "no frame number in the file name (expected <name>_<frame>_keypoints.json)")
        out.append((n, p))
    out.sort()
    for (a, pa), (b, pb) in zip(out, out[1:]):
        if a == b:
            raise InputError(pb, f"frame {b} appears twice (also {pa.name})")
    return out


def _keypoints(person: dict, key: str, n: int | None, path, frame: int, k: int) -> np.ndarray | None:
    """(J, 3) array of x, y, c from a flat list, or None when the key is absent or empty."""
    flat = person.get(key)
    if flat is None or (isinstance(flat, list) and len(flat) == 0):
        return None
    try:
        a = np.asarray(flat, dtype=np.float64)
    except (TypeError, ValueError):
        raise InputError(path, f"{key} of person {k} is not a list of numbers", record=f"frame {frame}")
    if a.ndim != 1 or a.size % 3 or (n is not None and a.size != 3 * n):
        want = f"{3 * n}" if n is not None else "a multiple of 3"
        raise InputError(path, f"{key} of person {k} has {a.size} values, expected {want}", record=f"frame {frame}")
    if not np.isfinite(a).all():
        raise InputError(path, f"{key} of person {k} has a non-finite value", record=f"frame {frame}")
    return a.reshape(-1, 3)


def parse_frame(obj, path, frame: int, n_body: int | None = None) -> list[dict[str, np.ndarray]]:
    """The people of one parsed OpenPose JSON frame: per person {"body": (J,3), "face": (70,3), ...}."""
    if not isinstance(obj, dict) or not isinstance(obj.get("people"), list):
        raise InputError(path, 'expected an object with a "people" list', record=f"frame {frame}")
    people = []
    for k, person in enumerate(obj["people"]):
        if not isinstance(person, dict):
            raise InputError(path, f"person {k} is not an object", record=f"frame {frame}")
        body = _keypoints(person, "pose_keypoints_2d", n_body, path, frame, k)
        if body is None:
            continue
        if body.shape[0] not in BODY_SKELETONS:
            raise InputError(path, f"pose_keypoints_2d of person {k} has {body.shape[0]} joints; expected 25 "
                                   "(BODY_25) or 18 (COCO)", record=f"frame {frame}")
        p = {"body": body}
        for part, key in _PARTS.items():
            kp = _keypoints(person, key, 70 if part == "face" else 21, path, frame, k)
            if kp is not None:
                p[part] = kp
        people.append(p)
    return people


def read_frame_file(path, frame: int, n_body: int | None = None) -> list[dict[str, np.ndarray]]:
    try:
        obj = json.loads(Path(path).read_bytes())
    except (json.JSONDecodeError, UnicodeDecodeError) as e:
        raise InputError(path, f"not valid JSON ({e})", record=f"frame {frame}") from None
    return parse_frame(obj, path, frame, n_body)


def _xy(kp: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """OpenPose writes 0, 0, 0 for a joint it did not find: those become NaN with confidence 0. Its face
    model reports confidences a little above 1 (up to 1.006 in the real samples): clipped to [0, 1]."""
    xy = kp[:, :2].astype(np.float32)
    c = np.clip(kp[:, 2], 0.0, 1.0).astype(np.float32)
    missing = (c <= 0) | ((kp[:, 0] == 0) & (kp[:, 1] == 0))
    xy[missing] = np.nan
    c[missing] = 0.0
    return xy, c


def track_speaker(bodies: list[list[np.ndarray]], upper: list[int], max_jump: float = 1.0,
                  reacquire: int = 25, default_scale: float = 100.0,
                  mirror: list[int] | None = None) -> list[int | None]:
    """Which person is the main speaker in each frame (index into that frame's list, or None).

    bodies[t] holds the (J, 3) keypoints of each person (x, y, c with NaN xy where missing). The speaker
    starts as the person with the highest mean confidence over the `upper` joints in the first frame with
    anyone; in each later frame it is the person nearest (mean distance over upper joints seen in both) to
    the speaker's last known pose. A nearest person farther than `max_jump` shoulder widths is someone else
    (the speaker is missing there); after `reacquire` frames without the speaker, it is chosen afresh by
    confidence. default_scale: the shoulder width in px assumed before one is measured. mirror: the
    permutation of `upper` that swaps left and right: the distance is the smaller of the two labellings,
    so a frame where the detector swapped the speaker's sides does not lose the speaker."""
    out: list[int | None] = []
    last = None  # (U, 2) last known upper-joint positions of the speaker
    scale = default_scale
    lost = 0
    for people in bodies:
        if not people:
            out.append(None)
            lost += 1
            continue
        ups = np.stack([p[upper] for p in people])  # (P, U, 3)
        if last is None or lost > reacquire:
            k = int(np.argmax(ups[:, :, 2].mean(axis=1)))  # missing joints have confidence 0
        else:
            xy = ups[None, :, :, :2]
            if mirror is not None:
                xy = np.concatenate([xy, ups[None, :, mirror, :2]])  # (labellings, P, U, 2)
            d = np.sqrt(((xy - last) ** 2).sum(axis=-1))  # NaN where either pose misses the joint
            seen = ~np.isnan(d)
            n = seen.sum(axis=-1)
            mean = np.where(n > 0, np.where(seen, d, 0.0).sum(axis=-1) / np.maximum(n, 1), np.inf)
            dist = mean.min(axis=0)
            k = int(np.argmin(dist))
            if not dist[k] <= max_jump * scale:
                out.append(None)
                lost += 1
                continue
        out.append(k)
        lost = 0
        cur = ups[k, :, :2]
        last = cur if last is None else np.where(np.isnan(cur), last, cur)
        # upper follows UPPER_NAMES: 2 is RShoulder, 5 LShoulder
        w = float(np.hypot(*(cur[2] - cur[5])))
        if np.isfinite(w) and w > 1:
            scale = w
    return out


def read_openpose_folder(folder, *, name: str | None = None, max_jump: float = 1.0, reacquire: int = 25,
                         frames: list[tuple[int, Path]] | None = None) -> OpenPoseVideo:
    """Read one video's OpenPose JSON folder and follow its main speaker (see track_speaker)."""
    folder = Path(folder)
    files = list_frame_files(folder) if frames is None else frames
    if not files:
        raise InputError(folder, "no OpenPose JSON files (*.json) in the folder")
    first, last = files[0][0], files[-1][0]
    t = last - first + 1
    per_frame: list[list[dict]] = [[] for _ in range(t)]
    present = np.zeros(t, dtype=bool)
    n_body = None
    for n, p in files:
        people = read_frame_file(p, n, n_body)
        if people and n_body is None:
            n_body = people[0]["body"].shape[0]  # every later frame must use the same body model
        per_frame[n - first] = people
        present[n - first] = True
    n_body = n_body or 25
    skel = get_skeleton(BODY_SKELETONS[n_body])
    upper = [skel.index(j) for j in UPPER_NAMES]
    bodies = []
    for people in per_frame:
        row = []
        for person in people:
            xy, c = _xy(person["body"])
            row.append(np.concatenate([xy, c[:, None]], axis=1))
        bodies.append(row)
    mirror = [UPPER_NAMES.index(n.replace("R", "#").replace("L", "R").replace("#", "L")) for n in UPPER_NAMES]
    who = track_speaker(bodies, upper, max_jump=max_jump, reacquire=reacquire, mirror=mirror)

    def stack(part: str, n_joints: int):
        have = any(part in person for people in per_frame for person in people)
        if not have:
            return None, None
        xy = np.full((t, n_joints, 2), np.nan, dtype=np.float32)
        conf = np.zeros((t, n_joints), dtype=np.float32)
        for i, k in enumerate(who):
            if k is not None and part in per_frame[i][k]:
                xy[i], conf[i] = _xy(per_frame[i][k][part])
        return xy, conf

    body, body_conf = stack("body", n_body)
    face, face_conf = stack("face", 70)
    hl, hl_conf = stack("hand_left", 21)
    hr, hr_conf = stack("hand_right", 21)
    hands = hands_conf = None
    if hl is not None or hr is not None:
        nan_hand = np.full((t, 21, 2), np.nan, np.float32)
        zero = np.zeros((t, 21), np.float32)
        hands = np.concatenate([hl if hl is not None else nan_hand, hr if hr is not None else nan_hand], axis=1)
        hands_conf = np.concatenate([hl_conf if hl is not None else zero, hr_conf if hr is not None else zero], 1)
    return OpenPoseVideo(name=name or folder.name, frame_numbers=np.arange(first, last + 1), skeleton=skel.name,
                         body=body, body_conf=body_conf, n_people=np.array([len(p) for p in per_frame]),
                         present=present, face=face, face_conf=face_conf, hands=hands, hands_conf=hands_conf)
