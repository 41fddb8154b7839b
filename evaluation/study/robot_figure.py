"""The study's robot figure: what the paper's robot (the gestureBot / MSRAbot of microsoft/gestureBotDesignKit)
would do with a motion. Pure numpy: joint angles, their limits, forward kinematics; drawing is robot_render.py.

The robot gets a motion the way it gets the generator's output: as the Labanotation score `tgt generate` writes
(`score.gesturebot.json`: the "total" keyframes of both wrists, each limb's direction and level,
library_build.generate_outputs.positions_score). As the gestureBot's player does (src/Libraries/gestureBot/
gestureBot.py of gestureBotDesignKit, read for its joint layout, limits and timing, not copied), the limbs'
Labanotation angles are interpolated between keyframes, sampled 10 times a second, and every sample becomes servo
targets; the servos move linearly from target to target. Each arm is a chain of four joints:

- shoulder_pitch: about the shoulder line; 0 = arm hanging down, +90 = upper arm pointing forward, 180 = up;
- shoulder_roll: abduction after the pitch; 0 = in the sagittal plane, +90 = out to the side;
- elbow_yaw: about the upper arm; + turns the bent forearm inwards (towards the body's midline);
- elbow_roll: elbow flexion; 0 = straight, +90 = forearm at right angles to the upper arm (forward at yaw 0).

All zero: both arms hang straight down. The limits are the gestureBot's servo ranges (its `servoAngleLimits`:
shoulder +-180, arm +-90 about the arm held out, elbow +-180, hand +-90) in this convention: the upper arm cannot
point across the body's midline (roll >= 0) and the elbow flexes at most 90 degrees either way (a negative flexion
is the same pose as a positive one with the yaw half a turn round, so the flexion is kept in [0, 90]). The head
and torso stay still: the scores' head column is always Forward Normal and they carry no torso. Segment
proportions are the gestureBot's (upper arm 72, forearm 50 units), scaled to the study's avatar
(evaluation/study/render.py) so that one camera frames both.

World frame as the canonical skeleton's: +x the robot's left, +y up, +z forward (towards the camera), metres,
pelvis (the torso's base) at the origin.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from tgt_dataset.presets import is_robot_study  # noqa: F401  (the study export preset decides the figure)

from tgt_dataset.skeletons import CANONICAL

JOINTS = ("shoulder_pitch", "shoulder_roll", "elbow_yaw", "elbow_roll")
ARMS = ("left", "right")  # angles are (..., 2 arms, 4 joints) in this order
SIDE = np.array([1.0, -1.0])  # +x is outwards for the left arm, -x for the right
LIMITS_DEG = {"shoulder_pitch": (-180.0, 180.0), "shoulder_roll": (0.0, 180.0), "elbow_yaw": (-180.0, 180.0),
              "elbow_roll": (0.0, 90.0)}
LOWER = np.array([LIMITS_DEG[j][0] for j in JOINTS])
UPPER = np.array([LIMITS_DEG[j][1] for j in JOINTS])
SAMPLE_HZ = 10.0  # the gestureBot's default sampling of a score (setSampling(10))


@dataclass(frozen=True)
class RobotBody:
    """Link sizes in metres (the gestureBot's proportions at the study avatar's scale)."""

    shoulder_x: float = 0.22  # shoulder joints at +-x
    shoulder_y: float = 0.45
    upper_arm: float = 0.27  # 72 units
    forearm: float = 0.19  # 50 units
    hand: float = 0.07
    torso_half: tuple = (0.165, 0.50, 0.09)  # box: x +-0.165, y 0 .. 0.50, z +-0.09
    base_half: tuple = (0.17, 0.10, 0.12)  # the base under the torso: x +-0.17, y -0.10 .. 0, z +-0.12
    neck: float = 0.06
    head_half: tuple = (0.12, 0.095, 0.09)  # head box half sizes (x, y, z)


BODY = RobotBody()
J = {n: i for i, n in enumerate(CANONICAL.joint_names)}


def clamp_angles(angles_deg: np.ndarray) -> np.ndarray:
    """(..., 2, 4) angles -> the same within the joints' limits."""
    return np.clip(np.asarray(angles_deg, np.float64), LOWER, UPPER)


def _rot_x(a: np.ndarray) -> np.ndarray:
    c, s = np.cos(a), np.sin(a)
    o, z = np.ones_like(a), np.zeros_like(a)
    return np.stack([np.stack([o, z, z], -1), np.stack([z, c, -s], -1), np.stack([z, s, c], -1)], -2)


def _rot_y(a: np.ndarray) -> np.ndarray:
    c, s = np.cos(a), np.sin(a)
    o, z = np.ones_like(a), np.zeros_like(a)
    return np.stack([np.stack([c, z, s], -1), np.stack([z, o, z], -1), np.stack([-s, z, c], -1)], -2)


def _rot_z(a: np.ndarray) -> np.ndarray:
    c, s = np.cos(a), np.sin(a)
    o, z = np.ones_like(a), np.zeros_like(a)
    return np.stack([np.stack([c, -s, z], -1), np.stack([s, c, z], -1), np.stack([z, z, o], -1)], -2)


def shoulder_rotation(pitch_deg, roll_deg, side) -> np.ndarray:
    """(...) angles -> (..., 3, 3): the upper arm's frame (its zero pose: hanging, forearm straight down)."""
    p, r = np.radians(pitch_deg), np.radians(roll_deg)
    return _rot_x(-p) @ _rot_z(np.asarray(side) * r)


def arm_directions(angles_deg: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(..., 2, 4) angles -> unit upper-arm and forearm directions, each (..., 2, 3)."""
    a = np.asarray(angles_deg, np.float64)
    side = np.broadcast_to(SIDE, a.shape[:-1])
    rs = shoulder_rotation(a[..., 0], a[..., 1], side)
    down = np.array([0.0, -1.0, 0.0])
    upper = rs @ down
    yaw, flex = np.radians(a[..., 2]), np.radians(a[..., 3])
    # the forearm in the upper arm's zero frame: flexed forwards, then turned about the (vertical) upper arm
    local = np.stack([np.zeros_like(flex), -np.cos(flex), np.sin(flex)], -1)
    local = (_rot_y(-side * yaw) @ local[..., None])[..., 0]
    fore = (rs @ local[..., None])[..., 0]
    return upper, fore


def forward_kinematics(angles_deg: np.ndarray, body: RobotBody = BODY) -> tuple[np.ndarray, np.ndarray]:
    """(T, 2, 4) joint angles (limits are applied) -> (T, 13, 3) the robot's joints in the canonical layout
    (pelvis = the torso's base, spine, neck = the neck's base, head = the head's centre, nose = the face's centre,
    shoulders, elbows, wrists, hips at the base's corners) and (T, 2, 3) hand tips (left, right)."""
    a = clamp_angles(angles_deg)
    upper, fore = arm_directions(a)
    n = a.shape[0]
    out = np.zeros((n, CANONICAL.n_joints, 3))
    top = body.torso_half[1]
    out[:, J["spine"]] = (0.0, top / 2, 0.0)
    out[:, J["neck"]] = (0.0, top, 0.0)
    head_y = top + body.neck + body.head_half[1]
    out[:, J["head"]] = (0.0, head_y, 0.0)
    out[:, J["nose"]] = (0.0, head_y, body.head_half[2])
    out[:, J["l_hip"]] = (body.base_half[0], -body.base_half[1], 0.0)
    out[:, J["r_hip"]] = (-body.base_half[0], -body.base_half[1], 0.0)
    hands = np.zeros((n, 2, 3))
    for k, (sh, el, wr) in enumerate((("l_shoulder", "l_elbow", "l_wrist"), ("r_shoulder", "r_elbow", "r_wrist"))):
        s = np.array([SIDE[k] * body.shoulder_x, body.shoulder_y, 0.0])
        out[:, J[sh]] = s
        out[:, J[el]] = s + body.upper_arm * upper[:, k]
        out[:, J[wr]] = out[:, J[el]] + body.forearm * fore[:, k]
        hands[:, k] = out[:, J[wr]] + body.hand * fore[:, k]
    return out, hands


def _unit(v: np.ndarray) -> np.ndarray:
    n = np.linalg.norm(v, axis=-1, keepdims=True)
    return v / np.maximum(n, 1e-12)


def inverse_kinematics(upper_dirs: np.ndarray, fore_dirs: np.ndarray, eps: float = 1e-3) -> np.ndarray:
    """(T, 2, 3) wanted upper-arm and forearm directions (world frame) -> (T, 2, 4) joint angles within the
    limits. What the limits forbid comes out as the nearest pose the robot can take: an upper arm pointing
    across the body stays in the sagittal plane, a forearm bent more than 90 degrees stops at 90. Where an angle
    is undefined (shoulder pitch with the arm straight out sideways, elbow yaw with the arm straight) the
    previous frame's value is kept (0 at the start), as the gestureBot's player keeps its last azimuth."""
    up = _unit(np.asarray(upper_dirs, np.float64))
    fo = _unit(np.asarray(fore_dirs, np.float64))
    n = up.shape[0]
    out = np.zeros((n, 2, 4))
    last = np.zeros((2, 4))
    for t in range(n):
        for k in range(2):
            s = SIDE[k]
            d = up[t, k]
            roll = np.degrees(np.arctan2(s * d[0], np.hypot(d[1], d[2])))
            pitch = np.degrees(np.arctan2(d[2], -d[1])) if np.hypot(d[1], d[2]) > eps else last[k, 0]
            pitch, roll = np.clip(pitch, *LIMITS_DEG["shoulder_pitch"]), np.clip(roll, *LIMITS_DEG["shoulder_roll"])
            rs = shoulder_rotation(pitch, roll, s)
            w = rs.T @ fo[t, k]  # the forearm in the upper arm's zero frame
            flex = np.degrees(np.arccos(np.clip(-w[1], -1.0, 1.0)))
            yaw = np.degrees(np.arctan2(-s * w[0], w[2])) if np.hypot(w[0], w[2]) > eps else last[k, 2]
            out[t, k] = last[k] = clamp_angles(np.array([pitch, roll, yaw, flex]))
    return out


def score_sample_times(key_times_ms: np.ndarray, sample_hz: float = SAMPLE_HZ) -> np.ndarray:
    """The times the gestureBot computes servo targets at: every keyframe, and every 1/sample_hz between two."""
    kt = np.unique(np.asarray(key_times_ms, np.float64))
    step = 1000.0 / sample_hz
    times = [kt]
    for a, b in zip(kt[:-1], kt[1:]):
        times.append(np.arange(a + step, b - 1e-6, step))
    return np.unique(np.concatenate(times))


def score_angles(score, sample_hz: float = SAMPLE_HZ) -> tuple[np.ndarray, np.ndarray]:
    """A Labanotation score (tgt_dataset.motion.scores.Score) -> (S,) sample times in ms and (S, 2, 4) servo
    targets: the limbs' Labanotation angles interpolated as the score player does, then inverse kinematics."""
    from tgt_dataset.motion.playback import angles_to_vectors, interpolate_angles

    times = score_sample_times(score.times_ms, sample_hz)
    theta, phi = interpolate_angles(score.times_ms, score.limbs, times)  # (S, 4): r elbow, r wrist, l elbow, l wrist
    flu = angles_to_vectors(theta, phi, np.eye(3))  # components along forward, left, up
    world = flu[..., [1, 2, 0]]  # -> x left, y up, z forward
    upper = np.stack([world[:, 2], world[:, 0]], 1)  # left, right upper arms
    fore = np.stack([world[:, 3], world[:, 1]], 1)
    return times, inverse_kinematics(upper, fore)


def servo_motion(sample_times_ms: np.ndarray, targets: np.ndarray, times_ms: np.ndarray) -> np.ndarray:
    """Servo targets -> (T, 2, 4) joint angles at `times_ms`: each joint moves linearly from one target to the
    next (held before the first and after the last)."""
    t = np.asarray(times_ms, np.float64)
    flat = np.asarray(targets, np.float64).reshape(len(sample_times_ms), -1)
    out = np.stack([np.interp(t, sample_times_ms, flat[:, j]) for j in range(flat.shape[1])], -1)
    return clamp_angles(out.reshape(len(t), 2, 4))


@dataclass(frozen=True)
class RobotMotion:
    angles: np.ndarray  # (T, 2, 4) degrees, within LIMITS_DEG
    joints: np.ndarray  # (T, 13, 3) the robot's joints in the canonical layout (forward_kinematics)
    hands: np.ndarray  # (T, 2, 3) hand tips
    n_keyframes: int


def robot_motion(positions: np.ndarray, fps: float, sample_hz: float = SAMPLE_HZ) -> RobotMotion:
    """(T, 13, 3) canonical motion (gap-free, e.g. render.on_figure's) -> what the robot does with it: the score
    `tgt generate` writes for the robot, played as the gestureBot plays it, on the robot's joints."""
    from library_build.generate_outputs import positions_score

    p = np.asarray(positions, np.float64)
    score = positions_score(p, fps, "stimulus")
    times, targets = score_angles(score, sample_hz)
    angles = servo_motion(times, targets, np.arange(len(p)) * 1000.0 / fps)
    joints, hands = forward_kinematics(angles)
    return RobotMotion(angles, joints, hands, len(score))
