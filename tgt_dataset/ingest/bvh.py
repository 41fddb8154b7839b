"""BVH motion capture: parse the hierarchy and motion, forward kinematics to joint positions.

Rotations: each joint's channels are applied in the order the file lists them (for `Zrotation Yrotation
Xrotation` the local rotation is Rz @ Ry @ Rx acting on column vectors), in degrees. A joint's local
translation is its OFFSET, except along an axis it has a position channel for (the root, usually): there the
channel is the position, as Biovision's files and the common readers have it (a root OFFSET is its rest
position; PyMO's walk has OFFSET y 35.4 and channel y 35.6 with the feet on the floor). End Sites are not
joints: joint counts are those of the ROOT/JOINT entries.

Units: BVH files carry no unit. `detect_unit` measures the rest-pose body (the largest extent of the joint
positions with all rotations zero: the height, or the arm span for a T-pose) and picks the unit that makes it
closest to 1.7 m on a log scale among metres, CMU's mocap unit (1/0.45 inch = 5.644 cm, kept by the CMU BVH
conversions), inches, centimetres and millimetres. A body whose extent is E file units is read as metres for
E < 7.2, the CMU unit for E < 44.9, inches for E < 107, centimetres for E < 538, else millimetres.
Override with `unit=`.
"""

from __future__ import annotations

import dataclasses
import logging
import math
import re
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from tgt_dataset.errors import InputError
from tgt_dataset.input_guard import excerpt, read_head, sniff_text, text_encoding
from tgt_dataset.skeletons import Skeleton, register_skeleton, skeleton_names

from .bvh_names import bvh_joint_map, could_be_trunk_joint

log = logging.getLogger(__name__)

UNITS = {"m": 1.0, "cmu": 0.0254 / 0.45, "inch": 0.0254, "cm": 0.01, "mm": 0.001}
BODY_HEIGHT_M = 1.7
_AXES = {"x": 0, "y": 1, "z": 2}
ENCODING_NAMES = {"utf-8": "UTF-8", "utf-16": "UTF-16", "cp1252": "Windows-1252", "latin-1": "Latin-1"}
LINE_LIMIT = 2 << 20  # characters in a line: real lines are under 30 kB (1,800 channels of 16 characters)
FK_FRAMES = 4096  # frames per block of forward kinematics (its temporaries are ~100 bytes a joint a frame)


@dataclass(frozen=True, eq=False)
class BvhMotion:
    joint_names: tuple[str, ...]
    parents: tuple[int, ...]
    offsets: np.ndarray  # (J, 3) file units
    channels: tuple[tuple[str, ...], ...]  # per joint, e.g. ("Xposition", ..., "Zrotation")
    motion: np.ndarray  # (T, C) all channels, file order
    frame_time: float  # seconds
    encoding: str = "utf-8"  # how the joint names were decoded (a key of ENCODING_NAMES)

    @property
    def fps(self) -> float:
        return 1.0 / self.frame_time

    @property
    def n_frames(self) -> int:
        return int(self.motion.shape[0])


def parse_bvh(text: str, path="<bvh>") -> BvhMotion:
    """A BVH held in a string; `read_bvh` streams a file."""
    return _parse(enumerate(text.splitlines(), 1), path, len(text))


def _parse(lines: Iterator[tuple[int, str]], path, size: int) -> BvhMotion:
    """Parse numbered lines: the hierarchy, then the motion straight into a (Frames, channels) array. `size`
    (characters or bytes in all) bounds how many rows a file can hold, so a false 'Frames:' allocates nothing
    beyond the file."""
    first = next(lines, (1, ""))[1]
    if first.strip().upper() != "HIERARCHY":
        raise InputError(path, "not a BVH file (first line must be HIERARCHY)", record="line 1")
    names, parents, offsets, channels = _hierarchy(lines, path)
    n_frames, frame_time = _motion_header(lines, path)
    n_ch = sum(len(c) for c in channels)
    motion = _motion_rows(lines, path, n_frames, n_ch, size)
    if not np.isfinite(motion).all():
        bad = int(np.flatnonzero(~np.isfinite(motion).all(1))[0])
        raise InputError(path, "non-finite motion value", record=f"frame {bad}")
    return BvhMotion(tuple(names), tuple(parents), np.array(offsets, dtype=np.float64), tuple(channels), motion,
                     float(frame_time))


def _hierarchy(lines, path) -> tuple[list, list, list, list]:
    """(names, parents, offsets, channels) of the joints, read up to and including the MOTION line."""
    names, parents, offsets, channels = [], [], [], []
    stack: list[int] = []  # joint index per open brace (-1 for an End Site)
    pending: int | None = None  # joint declared, waiting for its "{"
    for i, line in lines:
        tok = line.split()
        if not tok:
            continue
        key = tok[0].upper()
        where = f"line {i}"
        if key in ("ROOT", "JOINT"):
            if key == "ROOT" and names:
                raise InputError(path, "more than one ROOT (only single-skeleton files are supported)", record=where)
            if len(tok) < 2:
                raise InputError(path, f"{key} without a name", record=where)
            parent = next((j for j in reversed(stack) if j >= 0), -1) if key == "JOINT" else -1
            if key == "JOINT" and (not stack or stack[-1] < 0):
                raise InputError(path, "JOINT outside a joint's braces", record=where)
            names.append(" ".join(tok[1:]))
            parents.append(parent)
            offsets.append(np.zeros(3))
            channels.append(())
            pending = len(names) - 1
        elif key == "END":
            pending = -1
        elif tok[0] == "{":
            if pending is None:
                raise InputError(path, "'{' without a ROOT, JOINT or End Site", record=where)
            stack.append(pending)
            pending = None
        elif tok[0] == "}":
            if not stack:
                raise InputError(path, "unbalanced '}'", record=where)
            stack.pop()
        elif key == "OFFSET":
            if not stack:
                raise InputError(path, "OFFSET outside braces", record=where)
            try:
                off = np.array([float(v) for v in tok[1:4]])
            except ValueError:
                raise InputError(path, "OFFSET needs 3 numbers", record=where) from None
            if off.shape != (3,):
                raise InputError(path, "OFFSET needs 3 numbers", record=where)
            if stack[-1] >= 0:
                offsets[stack[-1]] = off
        elif key == "CHANNELS":
            if not stack or stack[-1] < 0:
                raise InputError(path, "CHANNELS outside a joint", record=where)
            try:
                n = int(tok[1])
            except (IndexError, ValueError):
                raise InputError(path, "CHANNELS needs a count", record=where) from None
            chans = tuple(tok[2:2 + n])
            bad = [c for c in chans if c.lower() not in {f"{a}{k}" for a in "xyz" for k in ("position", "rotation")}]
            if len(chans) != n or bad:
                raise InputError(path, f"bad CHANNELS {excerpt(' '.join(tok[1:]), 60)}", record=where)
            channels[stack[-1]] = chans
        elif key == "MOTION":
            break
        else:
            raise InputError(path, f"unexpected {excerpt(tok[0], 40)} in HIERARCHY", record=where)
    if stack or not names:
        raise InputError(path, "HIERARCHY is incomplete (unbalanced braces or no ROOT)")
    return names, parents, offsets, channels


def _motion_header(lines, path) -> tuple[int, float]:
    """'Frames: N' and 'Frame Time: s', in either order, after MOTION."""
    n_frames, frame_time = None, None
    for i, line in lines:
        ln = line.strip()
        if not ln:
            continue
        low = ln.lower()
        try:
            if low.startswith("frames:"):
                n_frames = int(ln.split(":", 1)[1])
            elif low.startswith("frame time:"):
                frame_time = float(ln.split(":", 1)[1])
            else:
                raise ValueError
        except ValueError:
            raise InputError(path, "expected 'Frames: N' and 'Frame Time: s'", record=f"line {i}") from None
        if n_frames is not None and frame_time is not None:
            break
    if n_frames is None or frame_time is None or not 0 < frame_time < math.inf:  # NaN fails it too
        raise InputError(path, "MOTION needs 'Frames:' and a positive 'Frame Time:'")
    return n_frames, frame_time


def _motion_rows(lines, path, n_frames: int, n_ch: int, size: int) -> np.ndarray:
    """The motion rows parsed one line at a time into a preallocated float64 array (numpy converts each
    value as float() does), so memory is the array's, not the text's. Rows past 'Frames:' are still
    checked and counted, for the message."""
    # a row of n_ch numbers takes at least 2 * n_ch characters: a file of `size` holds no more rows
    fits = max(0, min(n_frames, size // max(1, 2 * n_ch) + 1))
    motion = np.empty((fits, n_ch), dtype=np.float64)
    spare = np.empty(n_ch, dtype=np.float64)
    r = 0
    for k, line in lines:
        vals = line.split()
        if not vals:
            continue
        try:
            if len(vals) != n_ch:
                list(map(float, vals))  # a row that is not numbers is named so, whatever its length
                raise InputError(path, f"expected {n_ch} channel values, got {len(vals)}",
                                 record=f"frame {r} (line {k})")
            (motion[r] if r < fits else spare)[:] = vals
        except ValueError:
            raise InputError(path, "motion values must be numbers", record=f"frame {r} (line {k})") from None
        r += 1
    if r != n_frames:
        raise InputError(path, f"'Frames: {n_frames}' but {r} motion rows; if the rows are whole (a take cut or "
                               f"re-exported without its header), set the header to 'Frames: {r}', else re-export it")
    return motion


def read_bvh(path) -> BvhMotion:
    """Read a BVH file, streamed: memory is the motion array's (8 bytes a value, less than the text).

    Joint names are UTF-8 (BOM optional) or UTF-16 (BOM or NUL pattern); names that are not UTF-8 are read
    as Windows-1252, else Latin-1, and the fallback is logged and kept in `BvhMotion.encoding`."""
    p = Path(path)
    # size cap; binary data, or text that does not start with HIERARCHY, refused from the first KB
    sniff_text(p, "bvh", expect=r"(?i)HIERARCHY\b", what="a BVH file (first line HIERARCHY)")
    enc = text_encoding(read_head(p)) or "utf-8"
    wide = enc.startswith("utf-16")
    try:
        size = p.stat().st_size
        # Latin-1 maps every byte to one character and back: the names are decoded properly below
        with open(p, encoding=enc if wide else "latin-1", errors="replace" if wide else "strict") as f:
            bvh = _parse(_numbered(f, "\ufeff" if wide else "\xef\xbb\xbf", p), p, size)
    except FileNotFoundError:
        raise InputError(p, "file is missing") from None
    return dataclasses.replace(bvh, encoding="utf-16") if wide else _decode_names(bvh, p)


def _numbered(f, bom: str, path) -> Iterator[tuple[int, str]]:
    """(1-based line number, line) of an open text file, the BOM taken off the first line; a line longer than
    LINE_LIMIT is refused before it is split (a line of a million tokens would take 60 bytes a token)."""
    i = 0
    while line := f.readline(LINE_LIMIT):
        i += 1
        if len(line) >= LINE_LIMIT and not line.endswith("\n"):
            raise InputError(path, f"line longer than {LINE_LIMIT >> 20} MiB: not a line of a BVH file",
                             record=f"line {i}")
        yield i, (line[len(bom):] if i == 1 and line.startswith(bom) else line)


def _decode_names(bvh: BvhMotion, path: Path) -> BvhMotion:
    """Joint names read as Latin-1 characters (one a byte) decoded as UTF-8, else Windows-1252, else Latin-1."""
    raw = [n.encode("latin-1") for n in bvh.joint_names]
    if all(r.isascii() for r in raw):
        return bvh
    for enc in ("utf-8", "cp1252", "latin-1"):
        try:
            names = tuple(r.decode(enc) for r in raw)
            break
        except UnicodeDecodeError:
            continue
    if enc != "utf-8":
        odd = next(n for n in names if not n.isascii())
        log.warning("%s: joint names are not UTF-8; read as %s (e.g. %s)", path, ENCODING_NAMES[enc], excerpt(odd, 40))
    return dataclasses.replace(bvh, joint_names=names, encoding=enc)


def _axis_rotation(axis: int, deg: np.ndarray) -> np.ndarray:
    """(T, 3, 3) rotation about one axis by `deg` degrees (right-handed, column vectors)."""
    r = np.radians(deg)
    c, s = np.cos(r), np.sin(r)
    m = np.zeros((len(deg), 3, 3))
    a, b = (axis + 1) % 3, (axis + 2) % 3  # cyclic (y, z), (z, x), (x, y): Ry takes +z towards +x
    m[:, axis, axis] = 1.0
    m[:, a, a], m[:, a, b], m[:, b, a], m[:, b, b] = c, -s, s, c
    return m


def forward_kinematics(bvh: BvhMotion, *, rest: bool = False, scale: float = 1.0, axes: np.ndarray | None = None,
                       dtype=np.float64) -> np.ndarray:
    """(T, J, 3) joint positions in file units and the file's world axes. rest=True: one frame with every
    channel at zero (the rest pose of the offsets). `scale` and `axes` (a (3, 3) matrix) give `p * scale @
    axes.T` and `dtype` the result's type, with the same values as applying them to the whole float64 array.
    Computed FK_FRAMES frames at a time, so the rotations of every joint (9 values a joint a frame) and the
    float64 positions are held for one block only."""
    motion = np.zeros((1, bvh.motion.shape[1])) if rest else bvh.motion
    out = np.empty((motion.shape[0], len(bvh.joint_names), 3), dtype=dtype)
    for s in range(0, motion.shape[0], FK_FRAMES):
        block = _fk_block(bvh, motion[s:s + FK_FRAMES])
        if scale != 1.0 or axes is not None:
            block = block * scale @ (np.eye(3) if axes is None else axes).T
        out[s:s + FK_FRAMES] = block
    return out


def _fk_block(bvh: BvhMotion, motion: np.ndarray) -> np.ndarray:
    """forward_kinematics of some frames (the rows of `motion`)."""
    t, j = motion.shape[0], len(bvh.joint_names)
    rot = np.empty((j, t, 3, 3))
    pos = np.empty((j, t, 3))
    col = 0
    for k in range(j):
        local_r = np.broadcast_to(np.eye(3), (t, 3, 3)).copy()
        local_t = np.broadcast_to(bvh.offsets[k], (t, 3)).copy()
        for ch in bvh.channels[k]:
            axis = _AXES[ch[0].lower()]
            v = motion[:, col]
            col += 1
            if ch[1:].lower() == "position":
                local_t[:, axis] = v
            else:
                local_r = local_r @ _axis_rotation(axis, v)
        p = bvh.parents[k]
        if p < 0:
            rot[k], pos[k] = local_r, local_t
        else:  # parents come before children in a BVH hierarchy
            rot[k] = rot[p] @ local_r
            pos[k] = pos[p] + np.einsum("tij,tj->ti", rot[p], local_t)
    return pos.transpose(1, 0, 2)


def body_extent(bvh: BvhMotion) -> float:
    """Largest extent (file units) of the rest-pose joints along any axis."""
    rest = forward_kinematics(bvh, rest=True)[0]
    return float((rest.max(axis=0) - rest.min(axis=0)).max())


UPPER_BODY_M = 0.9  # rest-pose extent of a rig without legs (hips to head, arms hanging to below the hips)
_LEG = re.compile(r"knee|leg|foot|toe|ankle|shin|calf|thigh|heel", re.I)
_ARM = re.compile(r"shoulder|elbow|wrist|hand|arm|clavicle", re.I)


def detect_unit(bvh: BvhMotion) -> str:
    """The unit (key of UNITS) that makes the rest-pose body closest to BODY_HEIGHT_M (see module doc), or to
    UPPER_BODY_M for a rig with arms and no leg joint (tgt's own 13-joint export, upper-body captures): measured
    against a full body, such a rig in centimetres reads as inches."""
    e = body_extent(bvh)
    if e <= 0:
        return "m"
    names = bvh.joint_names
    upper = any(_ARM.search(n) for n in names) and not any(_LEG.search(n) for n in names)
    ref = UPPER_BODY_M if upper else BODY_HEIGHT_M
    return min(UNITS, key=lambda u: abs(math.log(e * UNITS[u] / ref)))


def _nearest_candidate(rest: np.ndarray, names: list[str], canon: str, target: np.ndarray) -> str | None:
    """Among the file's joints whose names could be `canon`, the one nearest `target` in the rest pose."""
    found = [i for i, n in enumerate(names) if could_be_trunk_joint(n, canon)]
    if not found:
        return None
    return names[min(found, key=lambda i: float(np.linalg.norm(rest[i] - target)))]


def place_trunk_joints(mapping: dict, bvh: BvhMotion) -> dict:
    """Choose the neck and spine among name matches by where they sit. Names alone mislead: a CMU rig's `Neck`
    starts at the chest, where the collar bones branch, and its base of the neck is `Neck1`. The canonical neck
    is the detector's (OpenPose's Neck lies between the shoulders), so it is the candidate nearest the shoulder
    midpoint; the spine is the candidate nearest the middle of pelvis and neck (OpenPose's spine by definition)."""
    out = dict(mapping)
    names = list(bvh.joint_names)
    if not all(k in out for k in ("pelvis", "l_shoulder", "r_shoulder")):
        return out
    rest = forward_kinematics(bvh, rest=True)[0]
    at = {k: rest[[names.index(s) for s in v]].mean(axis=0) for k, v in out.items()}
    neck = _nearest_candidate(rest, names, "neck", 0.5 * (at["l_shoulder"] + at["r_shoulder"]))
    if neck is not None:
        out["neck"] = (neck,)
        at["neck"] = rest[names.index(neck)]
    if "neck" in out:
        spine = _nearest_candidate(rest, names, "spine", 0.5 * (at["pelvis"] + at["neck"]))
        if spine is not None:
            out["spine"] = (spine,)
    return out


def bvh_skeleton(bvh: BvhMotion, name: str) -> Skeleton:
    """A skeleton built from the hierarchy and registered under `name`, mapped to canonical by joint name
    (neck and spine by name and place, `place_trunk_joints`)."""
    mapping = place_trunk_joints(bvh_joint_map(list(bvh.joint_names)), bvh)
    if "spine" not in mapping and "pelvis" in mapping and "neck" in mapping:
        mapping["spine"] = mapping["pelvis"] + mapping["neck"]  # rigs without a named spine joint
    if "neck" not in mapping and "l_shoulder" in mapping and "r_shoulder" in mapping:
        mapping["neck"] = mapping["l_shoulder"] + mapping["r_shoulder"]
    skel = Skeleton(name, bvh.joint_names, bvh.parents, mapping)
    if name not in skeleton_names() or _differs(name, skel):
        register_skeleton(skel)
    return skel


def _differs(name: str, skel: Skeleton) -> bool:
    from tgt_dataset.skeletons import get_skeleton

    old = get_skeleton(name)
    return old.joint_names != skel.joint_names or old.parents != skel.parents or old.to_canonical != skel.to_canonical


def project_axes(rest: np.ndarray, skel: Skeleton) -> np.ndarray:
    """(3, 3) signed axis permutation taking the file's world axes to the project's (+y up, +x the body's
    left, +z forward), found from the rest pose: up is the axis the pelvis-to-head (or -neck) vector points
    along most, left the one the right-to-left shoulder vector does; forward completes a right-handed frame."""
    m = skel.to_canonical
    names = list(skel.joint_names)

    def joint(canon):
        src = m.get(canon)
        return rest[[names.index(s) for s in src]].mean(axis=0) if src else None

    pelvis, top = joint("pelvis"), joint("head") if "head" in m else joint("neck")
    ls, rs = joint("l_shoulder"), joint("r_shoulder")
    if pelvis is None or top is None or ls is None or rs is None:
        return np.eye(3)  # cannot tell: keep the file's axes (BVH's usual y-up)
    up_v, left_v = top - pelvis, ls - rs
    up = int(np.argmax(np.abs(up_v)))
    left_c = np.abs(left_v).copy()
    left_c[up] = -1
    left = int(np.argmax(left_c))
    r = np.zeros((3, 3))
    r[1, up] = np.sign(up_v[up]) or 1.0
    r[0, left] = np.sign(left_v[left]) or 1.0
    r[2] = np.cross(r[0], r[1])
    return r
