"""3D joints -> Labanotation per frame, as Microsoft's LabanEditor computes it (Ikeuchi et al., IJCV 2018).

Body frame: v1 = shoulderL - shoulderR, v2 = spineMid - shoulderR; forward = v2 x v1, left = v1,
up = forward x left (all normalised). Limbs: upper arm (elbow - shoulder, scored as "elbow") and forearm
(wrist - elbow, scored as "wrist"), expressed in the body frame. Zenith theta from up gives the level,
azimuth phi (0 forward, +90 left) the direction. Everything is vectorised over frames.

A limb state is one small integer: direction * 3 + level for the 24 directional states, then Place High,
Place Low, and Place Normal (only read from hand-made files; LabanEditor never produces it). -1 = unknown.
"""

from __future__ import annotations

import numpy as np

from tgt_dataset.skeletons import CANONICAL, get_skeleton

DIRECTIONS = ("Forward", "Left Forward", "Left", "Left Backward", "Backward", "Right Backward", "Right",
              "Right Forward")
LEVELS = ("High", "Normal", "Low")
PLACE = "Place"
PLACE_HIGH, PLACE_LOW, PLACE_NORMAL = 24, 25, 26
UNKNOWN = -1
STATES: tuple[tuple[str, str], ...] = tuple((d, lv) for d in DIRECTIONS for lv in LEVELS) + (
    (PLACE, "High"), (PLACE, "Low"), (PLACE, "Normal"))
N_STATES = len(STATES)  # 27: the 26 of the distance plus Place Normal
FORWARD_NORMAL = STATES.index(("Forward", "Normal"))

# Score columns, in LabanEditor's order.
LIMBS = ("right elbow", "right wrist", "left elbow", "left wrist")

# The joints Labanotation reads (by canonical name) and their indices in the arrays a caller passes: the
# project's canonical 13, or Kinect v2's 25 (through the skeleton registry's Kinect -> canonical map).
_LABAN_JOINTS = {"shoulder_l": "l_shoulder", "shoulder_r": "r_shoulder", "spine_mid": "spine",
                 "elbow_l": "l_elbow", "elbow_r": "r_elbow", "wrist_l": "l_wrist", "wrist_r": "r_wrist"}
_KINECT = get_skeleton("kinect_v2")
CANONICAL_JOINTS = {k: CANONICAL.index(c) for k, c in _LABAN_JOINTS.items()}
KINECT_JOINTS = {k: _KINECT.index(_KINECT.to_canonical[c][0]) for k, c in _LABAN_JOINTS.items()}
JOINT_MAPS = {"kinect_v2": KINECT_JOINTS, "canonical": CANONICAL_JOINTS}

# Level bins on theta (degrees): < 22.5 Place High, < 67.5 High, < 112.5 Normal, < 157.5 Low, else Place Low.
_THETA_EDGES = np.array([22.5, 67.5, 112.5, 157.5])
_LEVEL_OF_BIN = np.array([PLACE_HIGH, 0, 1, 2, PLACE_LOW], dtype=np.int8)
_STATE_INDEX = {s: i for i, s in enumerate(STATES)}


def state_code(direction: str, level: str) -> int:
    """(direction, level) as written in scores -> state code. Raises ValueError on an unknown pair."""
    key = (str(direction).strip(), str(level).strip())
    try:
        return _STATE_INDEX[key]
    except KeyError:
        raise ValueError(f"unknown Labanotation state {key[0]!r} {key[1]!r}; directions: "
                         f"{', '.join(DIRECTIONS + (PLACE,))}; levels: {', '.join(LEVELS)}") from None


def state_symbol(code: int) -> tuple[str, str]:
    """State code -> (direction, level)."""
    if not 0 <= int(code) < N_STATES:
        raise ValueError(f"state code {code} is not a Labanotation state (0..{N_STATES - 1})")
    return STATES[int(code)]


def _cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    # written out: np.cross is several times slower on (T, 3)
    return np.stack([a[..., 1] * b[..., 2] - a[..., 2] * b[..., 1],
                     a[..., 2] * b[..., 0] - a[..., 0] * b[..., 2],
                     a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0]], axis=-1)


def _unit(v: np.ndarray) -> np.ndarray:
    with np.errstate(invalid="ignore", divide="ignore"):
        return v / np.sqrt((v * v).sum(axis=-1, keepdims=True))


def body_frame(shoulder_l, shoulder_r, spine_mid) -> np.ndarray:
    """(..., 3) joints -> (..., 3, 3) rows forward, left, up (unit vectors, same space as the joints)."""
    sl, sr, sm = (np.asarray(a, dtype=np.float64) for a in (shoulder_l, shoulder_r, spine_mid))
    v1 = sl - sr
    forward = _unit(_cross(sm - sr, v1))
    left = _unit(v1)
    up = _unit(_cross(forward, left))
    return np.stack([forward, left, up], axis=-2)


def limb_vectors(shoulder_l, shoulder_r, elbow_l, elbow_r, wrist_l, wrist_r) -> np.ndarray:
    """(T, 3) joints -> (T, 4, 3) limb vectors in LIMBS order (upper arms from shoulders, forearms from elbows)."""
    sl, sr, el, er, wl, wr = (np.asarray(a, dtype=np.float64) for a in
                              (shoulder_l, shoulder_r, elbow_l, elbow_r, wrist_l, wrist_r))
    return np.stack([er - sr, wr - er, el - sl, wl - el], axis=-2)


def limb_angles(vectors: np.ndarray, frame: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(T, L, 3) vectors and (T, 3, 3) or (3, 3) body frames -> theta, phi in degrees, each (T, L).

    theta: 0..180 from up; phi: -180..180, 0 forward, +90 left. A zero vector gives theta 0 (LabanEditor's)."""
    frame = np.asarray(frame, dtype=np.float64)
    if frame.ndim == 2:
        frame = frame[None]
    local = np.einsum("tij,tlj->tli", frame, vectors)  # components along forward, left, up
    x, y, z = local[..., 0], local[..., 1], local[..., 2]
    r = np.sqrt(x * x + y * y + z * z)
    with np.errstate(invalid="ignore", divide="ignore"):
        cos_t = np.where(r > 0, z / r, 1.0)
    theta = np.degrees(np.arccos(np.clip(cos_t, -1.0, 1.0)))
    phi = np.degrees(np.arctan2(y, x))
    theta[np.isnan(r)] = np.nan
    return theta, phi


def quantize(theta, phi) -> np.ndarray:
    """Angles in degrees -> state codes (int8), LabanEditor's sectors; NaN -> UNKNOWN.

    Direction sectors are (lo, hi]: (-22.5, 22.5] Forward, (22.5, 67.5] Left Forward, ... ; level bins as
    _THETA_EDGES. Place High / Place Low ignore the direction."""
    theta = np.asarray(theta, dtype=np.float64)
    phi = np.asarray(phi, dtype=np.float64)
    bad = np.isnan(theta) | np.isnan(phi)
    if bad.any():
        theta, phi = np.where(bad, 90.0, theta), np.where(bad, 0.0, phi)
    direction = np.ceil((phi - 22.5) / 45.0).astype(np.int8) % 8
    level = _LEVEL_OF_BIN[np.searchsorted(_THETA_EDGES, theta, side="right")]
    codes = np.where(level >= PLACE_HIGH, level, direction * 3 + level).astype(np.int8)
    codes[bad] = UNKNOWN
    return codes


_JOINT_ORDER = ("shoulder_l", "shoulder_r", "spine_mid", "elbow_l", "elbow_r", "wrist_l", "wrist_r")
_CHUNK = 32768  # frames per block: the temporaries stay in cache (2-3x faster than whole takes)


def _cross0(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Cross product of components-first (3, n) arrays."""
    return np.stack([a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]])


def _codes_block(q: np.ndarray, frame: np.ndarray | None) -> np.ndarray:
    """(3, 7, n) joints, components first (for speed), in _JOINT_ORDER -> (n, 4) codes.
    frame: (3, 3) rows forward, left, up for every frame, or None for a body frame per frame."""
    sl, sr, sm, el, er, wl, wr = (q[:, k] for k in range(7))
    with np.errstate(invalid="ignore", divide="ignore"):
        if frame is None:
            v1 = sl - sr
            f = _cross0(sm - sr, v1)
            f /= np.sqrt((f * f).sum(axis=0))
            lf = v1 / np.sqrt((v1 * v1).sum(axis=0))
            u = _cross0(f, lf)
            u /= np.sqrt((u * u).sum(axis=0))
        else:
            f, lf, u = (row.reshape(3, 1) for row in np.asarray(frame, dtype=np.float64))
        v = np.stack([er - sr, wr - er, el - sl, wl - el], axis=1)  # (3, 4, n)
        x = v[0] * f[0] + v[1] * f[1] + v[2] * f[2]
        y = v[0] * lf[0] + v[1] * lf[1] + v[2] * lf[2]
        z = v[0] * u[0] + v[1] * u[1] + v[2] * u[2]
        r = np.sqrt(x * x + y * y + z * z)
        cos_t = np.where(r > 0, z / r, 1.0)  # a zero limb is "up", as LabanEditor's to_sphere has it
    theta = np.degrees(np.arccos(np.clip(cos_t, -1.0, 1.0)))
    theta[np.isnan(r)] = np.nan
    return quantize(theta, np.degrees(np.arctan2(y, x))).T


def labanotation(shoulder_l, shoulder_r, spine_mid, elbow_l, elbow_r, wrist_l, wrist_r,
                 body_frame_mode: str = "per_frame") -> np.ndarray:
    """(T, 3) joint tracks -> (T, 4) int8 state codes in LIMBS order.

    body_frame_mode: "per_frame" (LabanEditor's default, base rotation "every") or "first_frame"
    (LabanEditor's "first": the body frame of frame 0 for the whole take)."""
    tracks = [np.asarray(a) for a in (shoulder_l, shoulder_r, spine_mid, elbow_l, elbow_r, wrist_l, wrist_r)]
    stacked = np.stack([a.reshape(-1, 3) for a in tracks], axis=1)
    return labanotation_from_positions(stacked, dict(zip(_JOINT_ORDER, range(7))), body_frame_mode)


def labanotation_from_positions(positions, joints="kinect_v2", body_frame_mode: str = "per_frame") -> np.ndarray:
    """(T, J, 3) positions -> (T, 4) codes. `joints`: "kinect_v2", "canonical" or a dict like KINECT_JOINTS."""
    if body_frame_mode not in ("per_frame", "first_frame"):
        raise ValueError(f"body_frame must be per_frame or first_frame, got {body_frame_mode!r}")
    if isinstance(joints, str):
        if joints not in JOINT_MAPS:
            raise ValueError(f"no Labanotation joint map for {joints!r}; known: {', '.join(JOINT_MAPS)}")
        joints = JOINT_MAPS[joints]
    idx = [joints[k] for k in _JOINT_ORDER]
    p = np.asarray(positions)
    if p.ndim != 3 or p.shape[-1] != 3:
        raise ValueError(f"positions must be (frames, joints, 3), got {p.shape}")
    out = np.empty((p.shape[0], len(LIMBS)), dtype=np.int8)
    frame = None
    if body_frame_mode == "first_frame" and p.shape[0]:
        frame = body_frame(*(p[0, i] for i in idx[:3]))
    for start in range(0, p.shape[0], _CHUNK):
        block = p[start:start + _CHUNK]
        q = np.ascontiguousarray(block[:, idx].transpose(2, 1, 0), dtype=np.float64)
        out[start:start + _CHUNK] = _codes_block(q, frame)
    return out
