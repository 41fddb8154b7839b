"""3D pose augmentation for lifter training: the lifter learns from synthetic or few-speaker motion and must
work on people it never saw, so each training pose is varied in body proportions and arm configuration
before it is projected. Pure functions on (N, 13, 3) root-relative canonical poses."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from tgt_dataset.errors import TgtError
from tgt_dataset.skeletons import CANONICAL


J = CANONICAL.index
PARENTS = np.array(CANONICAL.parents)
MIRROR = np.arange(CANONICAL.n_joints)
for _a, _b in CANONICAL.mirror_pairs:
    MIRROR[_a], MIRROR[_b] = _b, _a
# Bones that share one scale factor (left and right alike), by child joint: limbs, whose foreshortening tells
# depth and so may vary little, and the trunk and head, whose rig-to-rig differences are large.
LIMB_GROUPS = (("l_shoulder", "r_shoulder"), ("l_elbow", "r_elbow"), ("l_wrist", "r_wrist"))
TRUNK_GROUPS = (("spine",), ("neck",), ("head", "nose"), ("l_hip", "r_hip"))


@dataclass(frozen=True)
class Augment:
    mirror_prob: float = 0.5  # swap left and right (x -> -x)
    bone_scale: float = 0.06  # each limb bone group (shoulder, upper arm, forearm) scaled by U(1 - s, 1 + s)
    trunk_scale: float = 0.25  # each trunk bone group (spine, neck, head, hips) scaled by U(1 - s, 1 + s)
    body_scale: float = 0.1  # the whole body scaled by U(1 - s, 1 + s)
    free_arm_prob: float = 0.25  # each arm given a new random pose (anywhere it can reach, hanging to overhead)
    arm_prob: float = 0.5  # each arm otherwise varied with this probability ...
    arm_deg: float = 50.0  # ... by a random rotation of up to this angle about the shoulder
    forearm_deg: float = 40.0  # ... and of the forearm about the elbow
    lean_deg: float = 8.0  # upper body tilted forward/back and sideways by up to this
    joint_offset_m: float = 0.05  # each torso joint moved by up to this (arms 30%, y 1.5x): rigs and
    # detectors put "the neck" or "the hip" in different places, which must not read as depth
    neck_back_m: float = 0.03  # neck, head and nose moved back (-z) by this before anything else: the synthetic
    # speakers' neck sits 2 cm in front of their shoulders, real rigs' 0-2 cm behind them (see docs/lifting.md)
    # sequences only (augment_sequences):
    moving_arm_prob: float = 0.0  # each arm of a window replaced by a new moving arm (`moving_arms`): the
    # synthetic speakers hold their hands in front, real people also let them hang and swing
    rest_arm_share: float = 0.6  # ... of those, the share near the hanging rest pose (swinging as in a walk)
    twist_deg: float = 0.0  # upper body turned about the vertical against the hips by up to this, oscillating

    def __post_init__(self):
        a = self
        if not (0 <= a.mirror_prob <= 1 and 0 <= a.arm_prob <= 1 and 0 <= a.free_arm_prob <= 1
                and 0 <= a.bone_scale < 1 and 0 <= a.trunk_scale < 1 and 0 <= a.body_scale < 1
                and 0 <= a.moving_arm_prob <= 1 and 0 <= a.rest_arm_share <= 1 and a.twist_deg >= 0):
            raise TgtError(f"augment: probabilities must be in [0, 1] and scales in [0, 1): {a}")


NO_AUGMENT = Augment(0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, moving_arm_prob=0.0, twist_deg=0.0)
# How far each joint may move under `joint_offset_m` (1 = the full amount); the pelvis is the origin.
OFFSET_WEIGHT = np.array([0.0 if n == "pelvis" else 0.3 if n.endswith(("elbow", "wrist")) else 1.0
                          for n in CANONICAL.joint_names])


def rotation_matrices(axis: np.ndarray, angle: np.ndarray) -> np.ndarray:
    """Rodrigues: unit axes (N, 3), angles (N,) radians -> (N, 3, 3)."""
    axis = axis / np.linalg.norm(axis, axis=-1, keepdims=True)
    x, y, z = axis[:, 0], axis[:, 1], axis[:, 2]
    c, s = np.cos(angle), np.sin(angle)
    k = np.zeros((len(axis), 3, 3))
    k[:, 0, 1], k[:, 0, 2], k[:, 1, 0], k[:, 1, 2], k[:, 2, 0], k[:, 2, 1] = -z, y, z, -x, -y, x
    eye = np.broadcast_to(np.eye(3), k.shape)
    return eye + s[:, None, None] * k + (1 - c)[:, None, None] * (k @ k)


def mirror(poses: np.ndarray) -> np.ndarray:
    out = poses[:, MIRROR].copy()
    out[..., 0] *= -1
    return out


def scale_bones(poses: np.ndarray, factors: np.ndarray) -> np.ndarray:
    """Scale every bone (parent -> child vector) by factors (N, 13) indexed by child, keeping directions."""
    out = np.array(poses, dtype=np.float64, copy=True)
    for c in range(1, CANONICAL.n_joints):  # parents come before children in the canonical order
        p = PARENTS[c]
        out[:, c] = out[:, p] + factors[:, c, None] * (poses[:, c] - poses[:, p])
    return out


def _rotate_about(poses, joints, pivot, rot):
    rel = poses[:, joints] - poses[:, pivot][:, None]
    poses[:, joints] = np.einsum("nij,nkj->nki", rot, rel) + poses[:, pivot][:, None]


def _random_rotations(rng, n, max_deg):
    axis = rng.normal(size=(n, 3))
    axis[np.linalg.norm(axis, axis=-1) < 1e-9] = (1.0, 0.0, 0.0)
    return rotation_matrices(axis, np.radians(rng.uniform(0, max_deg, size=n)))


def offset_joints(poses: np.ndarray, rng: np.random.Generator, scale: float) -> np.ndarray:
    """Move each joint on its own (not its children) by a random offset, the same for left and right
    (mirrored in x), up to `scale` x OFFSET_WEIGHT, 1.5 times that vertically."""
    n = len(poses)
    off = rng.uniform(-1.0, 1.0, size=(n, CANONICAL.n_joints, 3)) * np.array([1.0, 1.5, 1.0]) * scale
    centre = MIRROR == np.arange(CANONICAL.n_joints)
    off[:, centre, 0] = 0.0  # joint definitions are symmetric: a mid-line joint stays on the mid-line
    for a, b in CANONICAL.mirror_pairs:
        off[:, b] = off[:, a] * np.array([-1.0, 1.0, 1.0])
    return poses + off * OFFSET_WEIGHT[None, :, None]


def free_arm(poses: np.ndarray, side: str, rng: np.random.Generator) -> np.ndarray:
    """A new random arm pose with the same bone lengths: the upper arm anywhere from hanging (0 deg) to
    nearly overhead (170 deg) and from slightly behind the body to across its front, the elbow bent 0-145 deg
    in a random plane. Directions are in the body's own axes (x outwards for that side, y up, z forward)."""
    p = np.array(poses, dtype=np.float64, copy=True)
    n = len(p)
    sh, el, wr = J(f"{side}_shoulder"), J(f"{side}_elbow"), J(f"{side}_wrist")
    upper = np.linalg.norm(p[:, el] - p[:, sh], axis=-1, keepdims=True)
    fore = np.linalg.norm(p[:, wr] - p[:, el], axis=-1, keepdims=True)
    out = 1.0 if side == "l" else -1.0
    theta = np.arccos(rng.uniform(np.cos(np.radians(170.0)), 1.0, n))  # even over the sphere's area
    phi = np.radians(rng.uniform(-60.0, 150.0, n))  # 0 outwards, 90 forwards, 150 across the front
    d = np.stack([out * np.sin(theta) * np.cos(phi), -np.cos(theta), np.sin(theta) * np.sin(phi)], -1)
    perp = np.cross(d, rng.normal(size=(n, 3)))
    perp /= np.maximum(np.linalg.norm(perp, axis=-1, keepdims=True), 1e-9)
    bend = np.radians(rng.uniform(0.0, 145.0, n))[:, None]
    f = np.cos(bend) * d + np.sin(bend) * perp
    p[:, el] = p[:, sh] + upper * d
    p[:, wr] = p[:, el] + fore * f
    return p


def augment_poses(poses: np.ndarray, rng: np.random.Generator, aug: Augment) -> np.ndarray:
    """Vary root-relative poses (N, 13, 3): mirror, body and bone proportions, arm configuration, lean,
    joint placement."""
    p = np.array(poses, dtype=np.float64, copy=True)
    n = len(p)
    if n == 0:
        return p
    if aug.neck_back_m:
        p[:, [J("neck"), J("head"), J("nose")], 2] -= aug.neck_back_m
    flip = rng.random(n) < aug.mirror_prob
    p[flip] = mirror(p[flip])
    if aug.bone_scale > 0 or aug.trunk_scale > 0 or aug.body_scale > 0:
        f = np.ones((n, CANONICAL.n_joints))
        for groups, amount in ((LIMB_GROUPS, aug.bone_scale), (TRUNK_GROUPS, aug.trunk_scale)):
            for group in groups:
                g = rng.uniform(1 - amount, 1 + amount, size=n)
                for name in group:
                    f[:, J(name)] = g
        f *= rng.uniform(1 - aug.body_scale, 1 + aug.body_scale, size=(n, 1))
        p = scale_bones(p, f)
    for side in ("l", "r"):
        free = rng.random(n) < aug.free_arm_prob
        if free.any():
            p[free] = free_arm(p[free], side, rng)
        sel = np.flatnonzero((rng.random(n) < aug.arm_prob) & ~free)
        if len(sel) == 0 or aug.arm_deg <= 0 and aug.forearm_deg <= 0:
            continue
        sub = p[sel]
        _rotate_about(sub, [J(f"{side}_elbow"), J(f"{side}_wrist")], J(f"{side}_shoulder"),
                      _random_rotations(rng, len(sel), aug.arm_deg))
        _rotate_about(sub, [J(f"{side}_wrist")], J(f"{side}_elbow"), _random_rotations(rng, len(sel), aug.forearm_deg))
        p[sel] = sub
    if aug.lean_deg > 0:
        pitch = rotation_matrices(np.tile([1.0, 0.0, 0.0], (n, 1)), np.radians(rng.uniform(-1, 1, n) * aug.lean_deg))
        roll = rotation_matrices(np.tile([0.0, 0.0, 1.0], (n, 1)), np.radians(rng.uniform(-1, 1, n) * aug.lean_deg))
        upper = [J(x) for x in CANONICAL.joint_names if x not in ("pelvis", "l_hip", "r_hip")]
        _rotate_about(p, upper, J("pelvis"), pitch @ roll)
    if aug.joint_offset_m > 0:
        p = offset_joints(p, rng, aug.joint_offset_m)
    return p


def augment_sequences(windows: np.ndarray, rng: np.random.Generator, aug: Augment, fps: float = 25.0
                      ) -> np.ndarray:
    """Vary root-relative pose windows (B, T, 13, 3) with one draw per window, so each stays a plausible
    motion: mirror, body and bone proportions, a constant extra rotation of each arm about the shoulder
    (and of the forearm about the elbow), or a new moving arm (`moving_arm_prob`), an oscillating twist of
    the upper body against the hips, lean, joint placement. `free_arm_prob` (a new static arm pose) is not
    used: it would freeze the arm."""
    w = np.array(windows, dtype=np.float64, copy=True)
    b, t = w.shape[:2]
    if b == 0 or t == 0:
        return w

    def rep(a):  # per-window values -> per frame
        return np.repeat(a, t, axis=0)

    if aug.neck_back_m:
        w[:, :, [J("neck"), J("head"), J("nose")], 2] -= aug.neck_back_m
    flip = rng.random(b) < aug.mirror_prob
    w[flip] = mirror(w[flip].reshape(-1, CANONICAL.n_joints, 3)).reshape(-1, t, CANONICAL.n_joints, 3)
    p = w.reshape(b * t, CANONICAL.n_joints, 3)
    if aug.bone_scale > 0 or aug.trunk_scale > 0 or aug.body_scale > 0:
        f = np.ones((b, CANONICAL.n_joints))
        for groups, amount in ((LIMB_GROUPS, aug.bone_scale), (TRUNK_GROUPS, aug.trunk_scale)):
            for group in groups:
                g = rng.uniform(1 - amount, 1 + amount, size=b)
                for name in group:
                    f[:, J(name)] = g
        f *= rng.uniform(1 - aug.body_scale, 1 + aug.body_scale, size=(b, 1))
        p = scale_bones(p, rep(f))
    p = p.reshape(b, t, CANONICAL.n_joints, 3)
    for side in ("l", "r"):
        moving = rng.random(b) < aug.moving_arm_prob if aug.moving_arm_prob > 0 else np.zeros(b, bool)
        if moving.any():
            p[moving] = moving_arms(p[moving], side, rng, aug.rest_arm_share, fps)
        sel = np.flatnonzero((rng.random(b) < aug.arm_prob) & ~moving)
        if not len(sel) or (aug.arm_deg <= 0 and aug.forearm_deg <= 0):
            continue
        sub = p[sel]
        _rotate_windows(sub, [J(f"{side}_elbow"), J(f"{side}_wrist")], J(f"{side}_shoulder"),
                        _random_rotations(rng, len(sel), aug.arm_deg))
        _rotate_windows(sub, [J(f"{side}_wrist")], J(f"{side}_elbow"), _random_rotations(rng, len(sel), aug.forearm_deg))
        p[sel] = sub
    if aug.twist_deg > 0:
        _twist_windows(p, rng, aug.twist_deg, fps)
    if aug.lean_deg > 0:
        pitch = rotation_matrices(np.tile([1.0, 0.0, 0.0], (b, 1)), np.radians(rng.uniform(-1, 1, b) * aug.lean_deg))
        roll = rotation_matrices(np.tile([0.0, 0.0, 1.0], (b, 1)), np.radians(rng.uniform(-1, 1, b) * aug.lean_deg))
        upper = [J(x) for x in CANONICAL.joint_names if x not in ("pelvis", "l_hip", "r_hip")]
        _rotate_windows(p, upper, J("pelvis"), pitch @ roll)
    p = p.reshape(b * t, CANONICAL.n_joints, 3)
    if aug.joint_offset_m > 0:
        off = offset_joints(np.zeros((b, CANONICAL.n_joints, 3)), rng, aug.joint_offset_m)
        p = p + rep(off)
    return p.reshape(b, t, CANONICAL.n_joints, 3)


def _rotate_windows(w: np.ndarray, joints, pivot: int, rot: np.ndarray) -> None:
    """In place: windows (B, T, 13, 3), `joints` turned about `pivot` by one rotation (B, 3, 3) per window."""
    rel = w[:, :, joints] - w[:, :, pivot][:, :, None]
    b, t, n, _ = rel.shape
    w[:, :, joints] = np.matmul(rel.reshape(b, t * n, 3), rot.transpose(0, 2, 1)).reshape(b, t, n, 3) \
        + w[:, :, pivot][:, :, None]


def _oscillation(rng: np.random.Generator, b: int, t: int, amplitude: np.ndarray, freq_hz: np.ndarray, fps: float
                 ) -> np.ndarray:
    """(B, T) sinusoids of per-window amplitude and frequency, random phase."""
    time_s = np.arange(t)[None, :] / float(fps)
    phase = rng.uniform(0.0, 2 * np.pi, size=(b, 1))
    return amplitude[:, None] * np.sin(2 * np.pi * freq_hz[:, None] * time_s + phase)


def moving_arms(windows: np.ndarray, side: str, rng: np.random.Generator, rest_share: float = 0.6,
                fps: float = 25.0) -> np.ndarray:
    """Windows (B, T, 13, 3) with one arm replaced by a new moving arm of the same bone lengths (frame by
    frame). The upper arm's direction is a flexion `a` (0 hanging, + forwards, - backwards) and an abduction
    `b` (sideways, outwards), the elbow a bend `e` in the flexion plane, the forearm turned about the upper
    arm by a twist; each angle is a base value plus a sinusoid. A `rest_share` of the arms hang near rest and
    swing as in a walk (base a -15..20, b 3..20, e 0..35 deg; swing up to 30 deg at 0.4-1.2 Hz); the others
    go anywhere (a -30..150, b -20..80, e 0..140; slower, smaller oscillation). Directions are in the body's
    axes: x outwards for the left side, y up, z forwards."""
    w = np.array(windows, dtype=np.float64, copy=True)
    nb, t = w.shape[:2]
    if nb == 0 or t == 0:
        return w
    sh, el, wr = J(f"{side}_shoulder"), J(f"{side}_elbow"), J(f"{side}_wrist")
    upper = np.linalg.norm(w[:, :, el] - w[:, :, sh], axis=-1, keepdims=True)
    fore = np.linalg.norm(w[:, :, wr] - w[:, :, el], axis=-1, keepdims=True)
    out = 1.0 if side == "l" else -1.0
    rest = rng.random(nb) < rest_share
    u = lambda lo, hi: rng.uniform(lo, hi, nb)  # noqa: E731
    a0 = np.where(rest, u(-15.0, 20.0), u(-30.0, 150.0))
    b0 = np.where(rest, u(3.0, 20.0), u(-20.0, 80.0))
    e0 = np.where(rest, u(0.0, 35.0), u(0.0, 140.0))
    twist = u(-40.0, 40.0)
    freq = np.where(rest, u(0.4, 1.2), u(0.1, 0.8))
    a = a0[:, None] + _oscillation(rng, nb, t, np.where(rest, u(0.0, 30.0), u(0.0, 25.0)), freq, fps)
    bb = b0[:, None] + _oscillation(rng, nb, t, u(0.0, 8.0), freq, fps)
    e = np.clip(e0[:, None] + _oscillation(rng, nb, t, np.where(rest, u(0.0, 20.0), u(0.0, 30.0)), freq, fps),
                0.0, 150.0)
    a, bb, e = np.radians(a), np.radians(np.maximum(bb, -20.0)), np.radians(e)

    def direction(flex):  # Rz(out * b) Rx(-flex) applied to straight down
        return np.stack([out * np.cos(flex) * np.sin(bb), -np.cos(flex) * np.cos(bb), np.sin(flex)], -1)

    d = direction(a)
    f = direction(a + e)
    rot = rotation_matrices(d.reshape(-1, 3), np.repeat(np.radians(twist) * out, t))
    f = np.einsum("nij,nj->ni", rot, f.reshape(-1, 3)).reshape(nb, t, 3)
    w[:, :, el] = w[:, :, sh] + upper * d
    w[:, :, wr] = w[:, :, el] + fore * f
    return w


def _twist_windows(w: np.ndarray, rng: np.random.Generator, max_deg: float, fps: float) -> None:
    """In place: the upper body (all but pelvis and hips) turned about the vertical through the pelvis by a
    constant plus an oscillation (walking's counter-rotation), the hips by -0.4 of that."""
    b, t = w.shape[:2]
    ang = np.radians(rng.uniform(-0.5, 0.5, (b, 1)) * max_deg
                     + _oscillation(rng, b, t, rng.uniform(0.0, 0.5 * max_deg, b), rng.uniform(0.4, 1.2, b), fps))
    hips = [J("l_hip"), J("r_hip")]
    upper = [J(x) for x in CANONICAL.joint_names if x not in ("pelvis", "l_hip", "r_hip")]
    for joints, k in ((upper, 1.0), (hips, -0.4)):
        c, s = np.cos(k * ang)[..., None], np.sin(k * ang)[..., None]
        rel = w[:, :, joints] - w[:, :, J("pelvis")][:, :, None]
        x, z = rel[..., 0].copy(), rel[..., 2].copy()
        rel[..., 0], rel[..., 2] = c * x + s * z, -s * x + c * z
        w[:, :, joints] = rel + w[:, :, J("pelvis")][:, :, None]
