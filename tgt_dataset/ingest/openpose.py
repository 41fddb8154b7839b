"""OpenPose JSON folders (algorithms.md §1.3): one file per frame, several people per frame.

`read_openpose_folder` reads a video's frames, follows the main speaker (`track_speaker`) and returns the
body (BODY_25 order, or COCO-18), face (70) and hands (2 x 21) of that person, with NaN where OpenPose wrote
`0, 0, 0` (a missing joint is never a position). Frame numbers come from the file names
(`<name>_000000000012_keypoints.json`); numbers absent from the folder are frames where nobody was written.

Joint layout (`keypoints=`): 25 points are BODY_25 or BODY_25B (same count, other order), 18 are COCO-18.
`auto` decides from the geometry (`detect_layout`) and stops when it cannot tell; BODY_25B is rewritten in
BODY_25 order with the neck and mid-hip derived (`derived`), its own points kept in `native`.
Coordinates (`coordinates=`): pixels, or normalised by OpenPose's `--keypoint_scale 3` (0..1) or `4` (-1..1),
detected by their range (`detect_coordinates`); normalised ones become pixels when the frame size is given,
else they are kept as 0..1 of the frame (space `image_norm`).
"""

from __future__ import annotations

import json
import re
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from tgt_dataset.errors import InputError, TgtError
from tgt_dataset.input_guard import sniff_text
from tgt_dataset.skeletons import Skeleton, get_skeleton, register_skeleton, skeleton_names

BODY_SKELETONS = {25: "openpose_body25", 18: "openpose_coco18"}
LAYOUTS = {"body25": 25, "body25b": 25, "coco18": 18}  # keypoints= value -> points a person
LAYOUT_LABELS = {"body25": "BODY_25", "body25b": "BODY_25B", "coco18": "COCO-18"}
KEYPOINTS_OPTIONS = ("auto", *LAYOUTS)
COORDINATES_OPTIONS = ("auto", "pixels", "unit", "signed")
NATIVE_SKELETON = {"body25b": "openpose_body25b"}  # layouts stored in BODY_25 order keep their own points too
# detect_layout: a point counts when its confidence exceeds this; the ratios are of the shoulder width
LAYOUT_MIN_CONF = 0.2
NECK_OFF_MAX = 0.35  # BODY_25/COCO-18: point 1 (neck) within this of the shoulders' midpoint ...
SHOULDER_NOSE_MIN = 0.4  # ... and both shoulders at least this far from the nose (also for BODY_25B)
EYE_NOSE_MAX = 0.35  # BODY_25B: points 1 and 2 (eyes) within this of the nose
LAYOUT_MIN_SHARE = 0.8  # the winning reading must explain this share of the people that favour one
UNIT_MAX = 1.001  # coordinates never beyond this (in absolute value) are normalised, not pixels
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
    layout: str = "body25"  # what the files hold: body25 | body25b | coco18 (body is BODY_25 order for 25)
    layout_evidence: str = ""  # how it was decided, for the report
    derived: np.ndarray | None = None  # (T, J) bool: body values computed from other points (BODY_25B's neck)
    native: np.ndarray | None = None  # (T, 25, 2) the points in the files' own order (BODY_25B), else None
    native_conf: np.ndarray | None = None
    coordinates: str = "pixels"  # what the files hold: pixels | unit (0..1) | signed (-1..1)
    space: str = "image_px"  # of the arrays: image_px, or image_norm (0..1 of the frame's width and height)
    notes: tuple[str, ...] = ()
    file_sha256: dict | None = None  # file name -> sha256 of the bytes read (the fast reader), for provenance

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
        if not p.is_file():  # a folder named like a frame file (e.g. a video folder "talk.json")
            continue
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
    except OverflowError:  # an integer beyond float64 (json reads 1e400 as inf, but 1000...0 as an int)
        raise InputError(path, f"{key} of person {k} has a non-finite value", record=f"frame {frame}")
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
    sniff_text(path, "openpose_json", expect=r"[\[{]")  # size cap; binary or non-JSON refused from the first KB
    try:
        obj = json.loads(Path(path).read_bytes())
    except (json.JSONDecodeError, UnicodeDecodeError, RecursionError) as e:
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
                  mirror: list[int] | None = None, min_scale: float = 1.0) -> list[int | None]:
    """Which person is the main speaker in each frame (index into that frame's list, or None).

    bodies[t] holds the (J, 3) keypoints of each person (x, y, c with NaN xy where missing). The speaker
    starts as the person with the highest mean confidence over the `upper` joints in the first frame with
    anyone; in each later frame it is the person nearest (mean distance over upper joints seen in both) to
    the speaker's last known pose. A nearest person farther than `max_jump` shoulder widths is someone else
    (the speaker is missing there); after `reacquire` frames without the speaker, it is chosen afresh by
    confidence. default_scale: the shoulder width in px assumed before one is measured (min_scale: the
    narrowest measured width that replaces it; both in the positions' units). mirror: the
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
            dist = mean_joint_distance(xy, last).min(axis=0)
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
        if np.isfinite(w) and w > min_scale:
            scale = w
    return out


def _seen(kp: np.ndarray) -> np.ndarray:
    """(..., J) True where a raw OpenPose point (x, y, c) is a detection: c > 0 and not written as 0, 0."""
    return (kp[..., 2] > 0) & ~((kp[..., 0] == 0) & (kp[..., 1] == 0))


def _layout_votes(people: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Per person (N, J, 3), whether points 0-6 read as a neck between the shoulders (BODY_25 / COCO-18:
    0 nose, 1 neck, 2 and 5 shoulders) or as eyes beside the nose (BODY_25B: 1-2 eyes, 5-6 shoulders).
    Returns (neck, eyes) bool arrays; a person without the confident points needed is neither."""
    n = len(people)
    if n == 0 or people.shape[1] < 7:
        return np.zeros(n, bool), np.zeros(n, bool)
    xy = people[:, :7, :2].astype(np.float64)
    ok = _seen(people[:, :7]) & (people[:, :7, 2] > LAYOUT_MIN_CONF)

    def d(a, b):
        return np.linalg.norm(xy[:, a] - xy[:, b], axis=-1)

    with np.errstate(invalid="ignore", divide="ignore"):
        w = d(2, 5)  # shoulder width if BODY_25
        neck_off = np.linalg.norm(xy[:, 1] - 0.5 * (xy[:, 2] + xy[:, 5]), axis=-1) / w
        neck = ok[:, [0, 1, 2, 5]].all(1) & (w > 0) & (neck_off < NECK_OFF_MAX) & \
            (np.minimum(d(2, 0), d(5, 0)) / w > SHOULDER_NOSE_MIN)
        wb = d(5, 6)  # shoulder width if BODY_25B
        eyes = ok[:, [0, 1, 2, 5, 6]].all(1) & (wb > 0) & (np.maximum(d(1, 0), d(2, 0)) / wb < EYE_NOSE_MAX) & \
            (np.minimum(d(5, 0), d(6, 0)) / wb > SHOULDER_NOSE_MIN)
    return neck & ~eyes, eyes & ~neck


def detect_layout(people, n_points: int, path="<poses>") -> tuple[str, str]:
    """The joint layout of OpenPose bodies with `n_points` points each, from the geometry of every person
    (people: arrays of (J, 3) or (N, J, 3) raw x, y, c). Returns (layout, evidence). 25 points: BODY_25 when
    at least LAYOUT_MIN_SHARE of the people that favour a reading put a neck at point 1 (within NECK_OFF_MAX
    shoulder widths of the midpoint of points 2 and 5, both shoulders over SHOULDER_NOSE_MIN from the nose),
    BODY_25B when as many put eyes at points 1-2 (within EYE_NOSE_MAX shoulder widths, points 5-6, of the
    nose); else an InputError naming `path` (no person shows the points, or the readings are mixed). 18
    points: COCO-18 unless half or more of those people contradict it (eyes at 1-2: an error)."""
    arrs = [np.reshape(np.asarray(a, dtype=np.float64), (-1, n_points, 3)) for a in people]
    allp = np.concatenate(arrs) if arrs else np.zeros((0, n_points, 3))
    neck, eyes = _layout_votes(allp)
    nn, ne, total = int(neck.sum()), int(eyes.sum()), len(allp)
    votes = nn + ne
    tally = (f"of {total} detected people, {nn} have a neck at point 1 between the shoulders 2 and 5, "
             f"{ne} have eyes at points 1-2 beside the nose")
    if n_points == 18:  # one layout has 18 points: the geometry can only contradict it
        if ne * 2 < votes or votes == 0:
            return "coco18", (f"COCO-18: 18 points; {nn} of {votes} people that show points 0-5 clearly have a "
                              "neck at point 1" if votes else "COCO-18: 18 points (no person shows points 0-5 "
                              "clearly)")
        raise InputError(path, f"18 points a person is COCO-18, but the geometry contradicts it ({tally}; COCO-18 "
                               "has the neck at 1); this reader takes BODY_25, BODY_25B and COCO-18 only")
    if n_points != 25:
        raise InputError(path, f"{n_points} points a person; expected 25 (BODY_25, BODY_25B) or 18 (COCO-18)")
    if votes and nn >= LAYOUT_MIN_SHARE * votes:
        return "body25", f"BODY_25: {nn} of {votes} people that show points 0-6 clearly have a neck at point 1"
    if votes and ne >= LAYOUT_MIN_SHARE * votes:
        return "body25b", f"BODY_25B: {ne} of {votes} people that show points 0-6 clearly have eyes at points 1-2"
    if not votes:
        raise InputError(path, f"cannot tell BODY_25 from BODY_25B: none of {total} detected people shows the "
                               f"nose, points 1-2 and the shoulders clearly (confidence > {LAYOUT_MIN_CONF:g}); "
                               "pass keypoints=body25 or keypoints=body25b")
    raise InputError(path, f"cannot tell BODY_25 from BODY_25B: {tally} (below {LAYOUT_MIN_SHARE:.0%} either "
                           "way); pass keypoints=body25 or keypoints=body25b")


def detect_coordinates(frames: list[tuple[int, Path, list[np.ndarray]]], path="<poses>") -> str:
    """pixels, unit (0..1, --keypoint_scale 3) or signed (-1..1, --keypoint_scale 4) from the range of every
    detected point (frames: (frame, file, raw (J, 3) arrays)). Normalised when no point goes beyond UNIT_MAX
    in absolute value (no person fits in a pixel), signed when some point is negative. A folder where some
    frames are normalised and others pixels is an InputError."""
    lo, hi, unit_like, px_like = np.inf, 0.0, None, None
    for n, f, arrays in frames:
        pts = [a[_seen(a), :2] for a in arrays]
        pts = np.concatenate(pts) if pts else np.zeros((0, 2))
        if not len(pts):
            continue
        m = float(np.abs(pts).max())
        lo, hi = min(lo, float(pts.min())), max(hi, m)
        if m <= UNIT_MAX:
            if len(pts) >= 3 and unit_like is None:
                unit_like = (n, f)
        elif px_like is None:
            px_like = (n, f)
    if hi == 0.0:
        return "pixels"  # nobody detected: nothing to scale
    if hi > UNIT_MAX:
        if unit_like is not None:
            n, f = unit_like
            raise InputError(f, "every point of this frame lies within -1..1 (normalised, OpenPose "
                                f"--keypoint_scale 3 or 4) while frame {px_like[0]} is in pixels ({px_like[1].name})",
                             record=f"frame {n}")
        return "pixels"
    return "signed" if lo < 0 else "unit"


def _check_coordinates(told: str, found: str, path) -> None:
    if told in ("unit", "signed") and found == "pixels":
        raise InputError(path, f"coordinates={told} but the points go beyond 1 (pixels?); pass coordinates=pixels "
                               "or auto")
    if told == "unit" and found == "signed":
        raise InputError(path, "coordinates=unit (0..1) but some points are negative; pass coordinates=signed "
                               "(-1..1, --keypoint_scale 4) or auto")


def normalised_space(coordinates: str, found: str | None, image_size) -> tuple[str, str]:
    """(space, report note) for normalised coordinates ("unit" 0..1 or "signed" -1..1): pixels when the frame
    size is known, else image_norm."""
    scale = "0..1 (OpenPose --keypoint_scale 3)" if coordinates == "unit" else "-1..1 (--keypoint_scale 4)"
    if image_size is not None:
        space, note = "image_px", (f"coordinates normalised {scale}, converted to pixels of a {image_size[0]:g} x "
                                   f"{image_size[1]:g} frame")
    else:
        space, note = "image_norm", (f"coordinates normalised {scale}, stored as such (image_norm: 0..1 of the "
                                     "frame's width and height; image_width and image_height turn them into "
                                     "pixels); the pixel-size filters are not applied")
    if coordinates == "unit" and found == "unit":
        note += "; a -1..1 output whose points never go below 0 looks the same: then pass coordinates=signed"
    return space, note


def mean_joint_distance(xy: np.ndarray, last: np.ndarray) -> np.ndarray:
    """Mean over the joints both poses see of the distance between `xy` (..., J, 2) and `last` (J, 2); inf
    where they share no joint (NaN marks a missing joint)."""
    d = np.sqrt(((xy - last) ** 2).sum(axis=-1))
    seen = ~np.isnan(d)
    n = seen.sum(axis=-1)
    return np.where(n > 0, np.where(seen, d, 0.0).sum(axis=-1) / np.maximum(n, 1), np.inf)


def _rescale(kp: np.ndarray, coordinates: str, size: tuple[float, float] | None) -> np.ndarray:
    """Raw (J, 3) normalised points -> 0..1 of the frame, or pixels of `size` (width, height); missing points
    stay 0, 0, 0. OpenPose's 0..1 puts (0, 0) at the top-left pixel and (1, 1) at the bottom-right one."""
    out = kp.copy()
    seen = _seen(kp)
    xy = out[seen, :2]
    if coordinates == "signed":
        xy = 0.5 * (xy + 1.0)
    if size is not None:
        xy = xy * (np.array(size, dtype=np.float64) - 1.0)
    out[seen, :2] = xy
    return out


_B25B = None


def _body25b_to_body25(kp: np.ndarray) -> np.ndarray:
    """Raw (25, 3) BODY_25B -> BODY_25 order. Neck = mean of the shoulders, MidHip = mean of the hips (as
    OpenPose's COCO neck is made), confidence the lower of the two, missing unless both are seen; UpperNeck and
    HeadTop have no BODY_25 slot (they stay in the native stream)."""
    global _B25B
    if _B25B is None:
        src = get_skeleton("openpose_body25b").joint_names
        _B25B = [src.index(n) if n in src else -1 for n in get_skeleton("openpose_body25").joint_names]
    out = np.zeros((25, 3))
    for i, j in enumerate(_B25B):
        if j >= 0:
            out[i] = kp[j]
    seen = _seen(kp)
    dst = get_skeleton("openpose_body25").index
    src = get_skeleton("openpose_body25b").index
    for name, (a, b) in (("Neck", ("LShoulder", "RShoulder")), ("MidHip", ("LHip", "RHip"))):
        ia, ib = src(a), src(b)
        if seen[ia] and seen[ib]:
            out[dst(name), :2] = 0.5 * (kp[ia, :2] + kp[ib, :2])
            out[dst(name), 2] = min(kp[ia, 2], kp[ib, 2])
    return out


def read_openpose_folder(folder, *, name: str | None = None, max_jump: float = 1.0, reacquire: int = 25,
                         frames: list[tuple[int, Path]] | None = None, keypoints: str = "auto",
                         coordinates: str = "auto", image_size: tuple[float, float] | None = None
                         ) -> OpenPoseVideo:
    """Read one video's OpenPose JSON folder and follow its main speaker (see track_speaker).

    keypoints: auto | body25 | body25b | coco18 (the module doc); coordinates: auto | pixels | unit | signed;
    image_size: (width, height) in pixels, to turn normalised coordinates into pixels.
    The fast reader (openpose_fast.py: orjson, every frame read once, the whole video in arrays) gives the
    same video as the reference reader below; anything it does not expect (a malformed file, odd sizes) is
    read again by the reference reader, whose checks name the problem."""
    if keypoints not in KEYPOINTS_OPTIONS:
        raise TgtError(f"keypoints={keypoints!r}; expected one of {', '.join(KEYPOINTS_OPTIONS)}")
    if coordinates not in COORDINATES_OPTIONS:
        raise TgtError(f"coordinates={coordinates!r}; expected one of {', '.join(COORDINATES_OPTIONS)}")
    from .openpose_fast import read_fast

    v = read_fast(folder, name=name, max_jump=max_jump, reacquire=reacquire, frames=frames, keypoints=keypoints,
                  coordinates=coordinates, image_size=image_size)
    if v is not None:
        return v
    return read_openpose_folder_reference(folder, name=name, max_jump=max_jump, reacquire=reacquire,
                                          frames=frames, keypoints=keypoints, coordinates=coordinates,
                                          image_size=image_size)


def read_openpose_folder_reference(folder, *, name: str | None = None, max_jump: float = 1.0,
                                   reacquire: int = 25, frames: list[tuple[int, Path]] | None = None,
                                   keypoints: str = "auto", coordinates: str = "auto",
                                   image_size: tuple[float, float] | None = None) -> OpenPoseVideo:
    """The reference reader: one frame at a time, every check on every value (the errors' wording)."""
    if keypoints not in KEYPOINTS_OPTIONS:
        raise TgtError(f"keypoints={keypoints!r}; expected one of {', '.join(KEYPOINTS_OPTIONS)}")
    if coordinates not in COORDINATES_OPTIONS:
        raise TgtError(f"coordinates={coordinates!r}; expected one of {', '.join(COORDINATES_OPTIONS)}")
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
            if keypoints != "auto" and LAYOUTS[keypoints] != n_body:
                raise InputError(p, f"keypoints={keypoints} expects {LAYOUTS[keypoints]} points a person, the "
                                    f"file has {n_body} ({'BODY_25 or BODY_25B' if n_body == 25 else 'COCO-18'})",
                                 record=f"frame {n}")
        per_frame[n - first] = people
        present[n - first] = True
    notes: list[str] = []

    # coordinates: pixels, or normalised (then 0..1 of the frame, or pixels when the frame size is known)
    found = detect_coordinates([(n, p, [a for person in per_frame[n - first] for a in person.values()])
                                for n, p in files], folder)
    if coordinates == "auto":
        coordinates = found
    else:
        _check_coordinates(coordinates, found, folder)
        if coordinates == "pixels" and found != "pixels":
            notes.append("coordinates=pixels given, though every point lies within -1..1 (normalised?)")
    space = "image_px"
    if coordinates != "pixels":
        for people in per_frame:
            for person in people:
                for k in person:
                    person[k] = _rescale(person[k], coordinates, image_size)
        space, note = normalised_space(coordinates, found, image_size)
        notes.append(note)

    # joint layout
    everyone = [person["body"] for people in per_frame for person in people]
    if n_body is None:
        layout, evidence = ("coco18" if keypoints == "coco18" else "body25b" if keypoints == "body25b"
                            else "body25"), "nobody detected"
    elif keypoints == "auto":
        layout, evidence = detect_layout(everyone, n_body, folder)
    else:
        layout, evidence = keypoints, f"{LAYOUT_LABELS[keypoints]}: keypoints={keypoints}"
        neck, eyes = _layout_votes(np.array(everyone))
        nn, ne = int(neck.sum()), int(eyes.sum())
        against = nn if keypoints == "body25b" else ne
        if against > LAYOUT_MIN_SHARE * max(nn + ne, 1):
            other = "a neck between the shoulders at point 1" if keypoints == "body25b" else \
                "eyes beside the nose at points 1-2 (BODY_25B)"
            notes.append(f"keypoints={keypoints} given, but {against} of {nn + ne} people show {other}")
    notes.insert(0, f"keypoints: {evidence}" + ("; neck and mid-hip derived from the shoulders and hips"
                                                if layout == "body25b" else ""))
    if layout in NATIVE_SKELETON:
        for people in per_frame:
            for person in people:
                person["native"] = person["body"]
                person["body"] = _body25b_to_body25(person["body"])
    n_body = n_body or LAYOUTS[layout]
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
    if space == "image_norm":  # shoulder widths are about a tenth of the frame, not 100 px
        who = track_speaker(bodies, upper, max_jump=max_jump, reacquire=reacquire, mirror=mirror,
                            default_scale=0.1, min_scale=1e-3)
    else:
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
    if body is None:  # nobody in any frame
        body, body_conf = np.full((t, n_body, 2), np.nan, np.float32), np.zeros((t, n_body), np.float32)
    native, native_conf = stack("native", 25)
    derived = None
    if layout in NATIVE_SKELETON:
        derived = np.zeros(body.shape[:2], dtype=bool)
        for j in ("Neck", "MidHip"):
            derived[:, skel.index(j)] = ~np.isnan(body[:, skel.index(j)]).any(-1)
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
                         present=present, face=face, face_conf=face_conf, hands=hands, hands_conf=hands_conf,
                         layout=layout, layout_evidence=evidence, derived=derived, native=native,
                         native_conf=native_conf, coordinates=coordinates, space=space, notes=tuple(notes))
