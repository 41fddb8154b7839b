"""Upper-body motion at 25 fps from gesture plans: wrist trajectories (minimum-jerk moves and spline strokes in
the speaker's gesture space), a rigid swaying, breathing torso, a nodding head, and two-bone inverse kinematics
for the arms, so every bone keeps the speaker's length in every frame.

Axes: metres, +y up, +x the speaker's left, +z the speaker's forward; the pelvis is the origin (root_rel_m).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.interpolate import CubicSpline
from scipy.ndimage import gaussian_filter1d

from ..skeletons import CANONICAL, get_skeleton
from .forms import FORMS
from .plan import BEAT, IMAGISTIC, GesturePlan
from .speakers import Speaker

J = CANONICAL.index
B25 = get_skeleton("openpose_body25").index
_SIDE = {"l": 1.0, "r": -1.0}
# hand positions (out, y, z) relative to the chest point, before the speaker's scaling
REST = {"clasped": (0.045, -0.24, 0.19), "sides": (0.22, -0.40, 0.06), "front": (0.12, -0.20, 0.24)}
HOME = (0.14, -0.08, 0.30)
BEAT_BASE = (0.16, -0.02, 0.32)
ELBOW_MIN_DEG = 40.0  # smallest interior elbow angle (a 140 degree flexion limit)


def minjerk(s: np.ndarray) -> np.ndarray:
    s = np.clip(s, 0.0, 1.0)
    return s * s * s * (10.0 - 15.0 * s + 6.0 * s * s)


@dataclass
class _Move:
    t0: float
    t1: float
    path: object  # callable s -> (n, 3)


def _slerp_path(origin: np.ndarray, p0: np.ndarray, p1: np.ndarray):
    """s -> points moving from p0 to p1 along an arc about `origin` (the shoulder): direction by spherical
    interpolation, distance linearly, as an arm swings rather than sliding through the shoulder."""
    a, b = p0 - origin, p1 - origin
    ra, rb = np.linalg.norm(a), np.linalg.norm(b)
    ua, ub = a / max(ra, 1e-9), b / max(rb, 1e-9)
    om = float(np.arccos(np.clip(ua @ ub, -1.0, 1.0)))
    if om < 1e-4 or om > np.pi - 1e-3:
        return lambda s: p0 + s[:, None] * (p1 - p0)
    so = np.sin(om)

    def f(s):
        s = s[:, None]
        u = (np.sin((1 - s) * om) * ua + np.sin(s * om) * ub) / so
        return origin + (ra + s * (rb - ra)) * u
    return f


class HandTrack:
    """Piecewise motion of one wrist target (torso frame): moves in time order, holding still between them.
    Point-to-point moves swing about `origin` (the shoulder); strokes follow their form's spline."""

    def __init__(self, start: np.ndarray, origin: np.ndarray):
        self.origin = np.asarray(origin, float)
        self.start = np.asarray(start, float)
        self.cur = self.start.copy()
        self.t = 0.0
        self.moves: list[_Move] = []

    def move_to(self, t0: float, t1: float, target) -> None:
        target = np.asarray(target, float)
        t0 = max(t0, self.t)
        p0 = self.cur.copy()
        # never faster than a real hand: at most 1.5 m/s on average (2.8 m/s peak)
        t1 = max(t1, t0 + max(1e-3, float(np.linalg.norm(target - p0)) / 1.5))
        self.moves.append(_Move(t0, t1, _slerp_path(self.origin, p0, target)))
        self.cur, self.t = target, t1

    def stroke(self, t0: float, t1: float, waypoints: np.ndarray) -> None:
        """Pass through waypoints (the first is where the hand is) with one minimum-jerk time profile."""
        pts = np.vstack([self.cur, waypoints[1:]])
        if len(pts) == 2:
            self.move_to(t0, t1, pts[1])
            return
        seg = np.linalg.norm(np.diff(pts, axis=0), axis=1)
        u = np.concatenate([[0.0], np.cumsum(np.maximum(seg, 1e-6))])
        u /= u[-1]
        spline = CubicSpline(u, pts, axis=0, bc_type="natural")
        t0 = max(t0, self.t)
        length = float(np.linalg.norm(np.diff(spline(np.linspace(0, 1, 50)), axis=0), axis=1).sum())
        t1 = max(t1, t0 + length / 1.6)  # guard: planning keeps strokes under 1.4 m/s on average
        self.moves.append(_Move(t0, t1, lambda s, f=spline: f(s)))
        self.cur, self.t = pts[-1].copy(), t1

    def sample(self, times: np.ndarray) -> np.ndarray:
        out = np.empty((len(times), 3))
        out[:] = self.start
        for m in self.moves:
            i0 = np.searchsorted(times, m.t0)
            i1 = np.searchsorted(times, m.t1)
            if i1 > i0:
                out[i0:i1] = m.path(minjerk((times[i0:i1] - m.t0) / (m.t1 - m.t0)))
            end = m.path(np.array([1.0]))[0]
            out[i1:] = end
        return out


class GestureSpace:
    """Maps (out, y, z) gesture-space points to the torso frame of one speaker."""

    def __init__(self, spk: Speaker):
        self.spk = spk
        self.s = spk.arm_length / 0.555
        self.chest_y = 2.0 * spk.torso_half - 0.12

    def point(self, side: str, p, scale: float = 1.0) -> np.ndarray:
        out, y, z = p
        k = self.s * self.spk.amplitude * scale
        zz = 0.1 + (z - 0.1) * self.s * (0.6 + 0.4 * self.spk.amplitude)
        return np.array([_SIDE[side] * out * k, self.chest_y + y * k, zz])

    def shoulder(self, side: str) -> np.ndarray:
        """The shoulder in the torso frame (breathing aside), as in body_motion."""
        return np.array([_SIDE[side] * self.spk.shoulder_half, 2.0 * self.spk.torso_half - 0.015, -0.02])

    def fixed(self, side: str, p) -> np.ndarray:
        """Rest-like poses scale with the body, not with the gesture amplitude."""
        out, y, z = p
        return np.array([_SIDE[side] * out * self.s, self.chest_y + y * self.s, 0.1 + (z - 0.1) * self.s])


def _sides(hands: str) -> list[str]:
    return ["l", "r"] if hands == "both" else [hands[0]]


def build_tracks(plans: list[GesturePlan], spk: Speaker, rng, fps: float) -> tuple[dict[str, HandTrack], list[float]]:
    """Wrist-target tracks for both hands over a talk (plans in time order); returns (tracks, beat hit times)."""
    gs = GestureSpace(spk)
    rest = {s: gs.fixed(s, REST[spk.rest_style]) for s in "lr"}
    home = {s: gs.fixed(s, HOME) for s in "lr"}
    tracks = {s: HandTrack(rest[s], gs.shoulder(s)) for s in "lr"}
    hits_all: list[float] = []
    for g in plans:
        if g.type not in (BEAT, IMAGISTIC) or not g.phases:
            if g.end - g.start > 1.5 and rng.random() < 0.3:  # a small self-adjustment while not gesturing
                s = "lr"[int(rng.integers(2))]
                tr = tracks[s]
                t0 = rng.uniform(g.start, g.end - 1.2)
                off = rng.normal(0.0, 0.02, 3)
                tr.move_to(t0, t0 + 0.5, tr.cur + off)
                tr.move_to(t0 + 0.6, t0 + 1.1, rest[s])
            continue
        active = _sides(g.hands)
        ph = {name: (a, b) for name, a, b in g.phases}
        p0, p1 = ph["preparation"]
        for s in "lr":
            if s not in active and np.linalg.norm(tracks[s].cur - rest[s]) > 0.02:
                tracks[s].move_to(p0, p0 + max(0.5, p1 - p0), rest[s])  # the idle hand settles
        jitter = {s: rng.normal(0.0, 0.02, 3) for s in active}
        if g.type == IMAGISTIC:
            form = FORMS[g.concept]
            for s in active:
                wp = np.array([gs.point(s, p, g.scale) for p in form.path]) + jitter[s]
                tracks[s].move_to(p0, p1, wp[0])
                tracks[s].stroke(*ph["stroke"], wp)
        else:
            hits = g.hits
            hits_all += hits
            amp = 0.07 * spk.amplitude * g.scale
            dd = 0.14 * spk.tempo
            for s in active:
                base = gs.fixed(s, BEAT_BASE) + jitter[s]
                up = base + np.array([0.0, 0.5 * amp, -0.01])
                tr = tracks[s]
                tr.move_to(p0, p1, up)
                for i, h in enumerate(hits):
                    emph = float(np.clip(rng.normal(1.0, 0.2), 0.6, 1.4))
                    hit = base + np.array([0.0, -0.5 * amp * emph, 0.015])
                    tr.move_to(h - dd if i else p1, h, hit)
                    if i + 1 < len(hits):
                        gap = hits[i + 1] - h
                        tr.move_to(h, h + min(0.5 * gap, 0.22 * spk.tempo), up + rng.normal(0.0, 0.008, 3))
                s0, s1 = ph["stroke"]
                tr.move_to(hits[-1], max(s1, hits[-1] + 0.06), base + np.array([0.0, 0.25 * amp, 0.0]))
        r0, r1 = ph["retraction"]
        for s in active:
            tracks[s].move_to(r0, r1, home[s] if g.retract_to == "home" else rest[s])
    for s in "lr":  # the talk ends at rest
        tr = tracks[s]
        if np.linalg.norm(tr.cur - rest[s]) > 1e-6:
            tr.move_to(tr.t + 0.05, tr.t + 0.6, rest[s])
    return tracks, hits_all


# ----------------------------------------------------------------------------- body


def _rx(a):
    c, s = np.cos(a), np.sin(a)
    z, o = np.zeros_like(a), np.ones_like(a)
    return np.stack([np.stack([o, z, z], -1), np.stack([z, c, -s], -1), np.stack([z, s, c], -1)], -2)


def _ry(a):
    c, s = np.cos(a), np.sin(a)
    z, o = np.zeros_like(a), np.ones_like(a)
    return np.stack([np.stack([c, z, s], -1), np.stack([z, o, z], -1), np.stack([-s, z, c], -1)], -2)


def _rz(a):
    c, s = np.cos(a), np.sin(a)
    z, o = np.zeros_like(a), np.ones_like(a)
    return np.stack([np.stack([c, -s, z], -1), np.stack([s, c, z], -1), np.stack([z, z, o], -1)], -2)


def _mv(R, v):
    """(T,3,3) @ (3,) or (T,3) -> (T,3)."""
    return np.einsum("tij,tj->ti", R, np.broadcast_to(v, (R.shape[0], 3)))


def smooth_noise(rng, n: int, sigma_frames: float, amplitude: float, dims: int = 1) -> np.ndarray:
    """Band-limited noise with standard deviation `amplitude` (Gaussian-filtered white noise)."""
    x = rng.normal(0.0, 1.0, (n + int(6 * sigma_frames), dims))
    x = gaussian_filter1d(x, sigma_frames, axis=0, mode="wrap")[: n]
    sd = x.std(axis=0, keepdims=True)
    x = x / np.where(sd > 0, sd, 1.0) * amplitude
    return x[:, 0] if dims == 1 else x


def two_bone_ik(shoulder, target, a: float, b: float, pole):
    """Elbow and wrist for a reach from `shoulder` towards `target` with upper arm `a` and forearm `b`; the
    reach is softly limited to the elbow's range (ELBOW_MIN_DEG .. nearly straight)."""
    d = target - shoulder
    c = np.linalg.norm(d, axis=-1, keepdims=True)
    u = d / np.maximum(c, 1e-9)
    c_max, c_knee = 0.99 * (a + b), 0.93 * (a + b)
    c_min = np.sqrt(a * a + b * b - 2 * a * b * np.cos(np.radians(ELBOW_MIN_DEG)))
    c_lo = 1.15 * c_min
    hi = c > c_knee
    c = np.where(hi, c_knee + (c_max - c_knee) * np.tanh((c - c_knee) / (c_max - c_knee)), c)
    lo = c < c_lo
    c = np.where(lo, c_lo - (c_lo - c_min) * np.tanh((c_lo - c) / (c_lo - c_min)), c)
    cos_a = np.clip((a * a + c * c - b * b) / (2 * a * c), -1.0, 1.0)
    v = pole - np.sum(pole * u, axis=-1, keepdims=True) * u
    vn = np.linalg.norm(v, axis=-1, keepdims=True)
    v = v / np.maximum(vn, 1e-9)
    elbow = shoulder + a * (cos_a * u + np.sqrt(1 - cos_a ** 2) * v)
    wrist = shoulder + c * u
    # wrist exactly b from the elbow (removes rounding drift)
    fw = wrist - elbow
    wrist = elbow + b * fw / np.linalg.norm(fw, axis=-1, keepdims=True)
    return elbow, wrist


@dataclass
class TalkMotion:
    canonical: np.ndarray  # (T, 13, 3) float64, root_rel_m
    body25: np.ndarray  # (T, 25, 3) the same body in OpenPose BODY_25 joints (eyes, ears, legs, feet added)


def body_motion(tracks: dict[str, HandTrack], hits: list[float], spk: Speaker, n_frames: int, fps: float,
                rng, drift_cm: float) -> TalkMotion:
    t = np.arange(n_frames) / fps
    T = n_frames
    # torso and head angles
    yaw_body = smooth_noise(rng, T, 3.0 * fps, np.radians(5.0))
    pitch = smooth_noise(rng, T, 1.2 * fps, spk.sway * 0.6) + np.radians(2.0)
    roll = smooth_noise(rng, T, 1.5 * fps, spk.sway * 0.5)
    breath = np.radians(1.0) * np.sin(2 * np.pi * spk.breathing_hz * t + rng.uniform(0, 2 * np.pi))
    pitch = pitch + 0.25 * breath
    head_yaw = smooth_noise(rng, T, 1.8 * fps, np.radians(spk.head_scan_deg) * 0.6)
    head_pitch = smooth_noise(rng, T, 1.0 * fps, np.radians(3.0))
    for h in hits:  # small nods on beats
        head_pitch += np.radians(rng.uniform(2.0, 5.0)) * np.exp(-0.5 * ((t - h - 0.04) / 0.09) ** 2)
    R_body = _ry(yaw_body)
    R_torso = R_body @ _rx(pitch) @ _rz(roll)
    R_head = R_torso @ _ry(head_yaw) @ _rx(head_pitch)

    P = np.zeros((T, 13, 3))
    P[:, J("l_hip")] = _mv(R_body, np.array([spk.hip_half, 0.0, 0.0]))
    P[:, J("r_hip")] = _mv(R_body, np.array([-spk.hip_half, 0.0, 0.0]))
    P[:, J("spine")] = _mv(R_torso, np.array([0.0, spk.torso_half, 0.0]))
    neck = _mv(R_torso, np.array([0.0, 2 * spk.torso_half, 0.0]))
    P[:, J("neck")] = neck
    head = neck + _mv(R_head, np.array([0.0, spk.neck_head, 0.015]))
    P[:, J("head")] = head
    P[:, J("nose")] = neck + _mv(R_head, np.array([0.0, spk.neck_head - 0.025, 0.11]))

    drift = {s: smooth_noise(rng, T, 0.6 * fps, drift_cm / 100.0, dims=3) for s in "lr"}
    for s in "lr":
        side = _SIDE[s]
        R_sh = R_torso @ _rz(side * 1.2 * breath)  # shoulders rise a little with each breath
        shoulder = neck + _mv(R_sh, np.array([side * spk.shoulder_half, -0.015, -0.02]))
        target = _mv(R_torso, tracks[s].sample(t) + drift[s])
        pole = _mv(R_torso, np.array([side * 0.5, -1.0, -0.35]) / np.sqrt(0.25 + 1 + 0.1225))
        elbow, wrist = two_bone_ik(shoulder, target, spk.upper_arm, spk.forearm, pole)
        P[:, J(f"{s}_shoulder")] = shoulder
        P[:, J(f"{s}_elbow")] = elbow
        P[:, J(f"{s}_wrist")] = wrist

    Q = np.zeros((T, 25, 3))
    for b25, c in (("Nose", "nose"), ("Neck", "neck"), ("RShoulder", "r_shoulder"), ("RElbow", "r_elbow"),
                   ("RWrist", "r_wrist"), ("LShoulder", "l_shoulder"), ("LElbow", "l_elbow"),
                   ("LWrist", "l_wrist"), ("MidHip", "pelvis"), ("RHip", "r_hip"), ("LHip", "l_hip")):
        Q[:, B25(b25)] = P[:, J(c)]
    for side, name in ((1.0, "L"), (-1.0, "R")):
        Q[:, B25(f"{name}Ear")] = head + _mv(R_head, np.array([side * 0.075, 0.0, 0.0]))
        Q[:, B25(f"{name}Eye")] = head + _mv(R_head, np.array([side * 0.032, 0.02, 0.085]))
        hip = P[:, J("l_hip" if side > 0 else "r_hip")]
        knee_dir = np.array([0.0, -1.0, 0.05]) / np.sqrt(1.0025)
        ankle_dir = np.array([0.0, -1.0, -0.05]) / np.sqrt(1.0025)
        knee = hip + _mv(R_body, knee_dir * spk.thigh)
        ankle = knee + _mv(R_body, ankle_dir * spk.shank)
        Q[:, B25(f"{name}Knee")] = knee
        Q[:, B25(f"{name}Ankle")] = ankle
        Q[:, B25(f"{name}Heel")] = ankle + _mv(R_body, np.array([0.0, -0.05, -0.05]))
        Q[:, B25(f"{name}BigToe")] = ankle + _mv(R_body, np.array([side * 0.02, -0.07, 0.17]))
        Q[:, B25(f"{name}SmallToe")] = ankle + _mv(R_body, np.array([side * 0.06, -0.07, 0.14]))
    return TalkMotion(P, Q)
