"""The robot figure of `tgt study export figure=robot`: the gestureBot's arm chains (robot_figure.py), played from
the score the generator writes for the robot, drawn with the study's camera (robot_render.py)."""

from __future__ import annotations

import json

import numpy as np
import pytest

from evaluation.study.robot_figure import (BODY, LIMITS_DEG, LOWER, UPPER, arm_directions, clamp_angles,
                                           forward_kinematics, inverse_kinematics, is_robot_study, robot_motion,
                                           score_angles, score_sample_times, servo_motion)
from tgt_dataset.skeletons import CANONICAL

from .conftest import export_args, lifelike

J = {n: i for i, n in enumerate(CANONICAL.joint_names)}
ARMS = (("l_shoulder", "l_elbow", "l_wrist"), ("r_shoulder", "r_elbow", "r_wrist"))


def _pose(left, right):
    return np.array([[left, right]], float)


def test_zero_angles_hang_both_arms_straight_down():
    joints, hands = forward_kinematics(np.zeros((1, 2, 4)))
    for k, (s, e, w) in enumerate(ARMS):
        sh, el, wr = joints[0, J[s]], joints[0, J[e]], joints[0, J[w]]
        assert np.allclose(el, sh + [0, -BODY.upper_arm, 0]) and np.allclose(wr, el + [0, -BODY.forearm, 0])
        assert np.allclose(hands[0, k], wr + [0, -BODY.hand, 0])
    assert joints[0, J["l_shoulder"], 0] > 0 > joints[0, J["r_shoulder"], 0]  # +x is the robot's left
    assert joints[0, J["head"], 1] > joints[0, J["neck"], 1] > joints[0, J["l_elbow"], 1]


@pytest.mark.parametrize("angles, upper, fore", [
    ([90, 0, 0, 0], [0, 0, 1], [0, 0, 1]),  # pitch 90: the straight arm points forward
    ([180, 0, 0, 0], [0, 1, 0], [0, 1, 0]),  # pitch 180: up
    ([0, 0, 0, 90], [0, -1, 0], [0, 0, 1]),  # elbow flexed 90: the forearm forward
    ([90, 0, 0, 90], [0, 0, 1], [0, 1, 0]),  # upper arm forward, forearm up
])
def test_known_poses_both_arms(angles, upper, fore):
    u, f = arm_directions(_pose(angles, angles))
    assert np.allclose(u[0], [upper, upper], atol=1e-9) and np.allclose(f[0], [fore, fore], atol=1e-9)


def test_roll_and_yaw_are_mirrored_between_the_arms():
    u, f = arm_directions(_pose([0, 90, 0, 0], [0, 90, 0, 0]))
    assert np.allclose(u[0], [[1, 0, 0], [-1, 0, 0]], atol=1e-9)  # both out to their own side
    u, f = arm_directions(_pose([0, 0, 90, 90], [0, 0, 90, 90]))
    assert np.allclose(f[0], [[-1, 0, 0], [1, 0, 0]], atol=1e-9)  # both forearms turned in, towards the midline


def test_links_are_rigid_in_any_pose():
    rng = np.random.default_rng(0)
    joints, hands = forward_kinematics(rng.uniform(LOWER, UPPER, (200, 2, 4)))
    for k, (s, e, w) in enumerate(ARMS):
        assert np.allclose(np.linalg.norm(joints[:, J[e]] - joints[:, J[s]], axis=-1), BODY.upper_arm)
        assert np.allclose(np.linalg.norm(joints[:, J[w]] - joints[:, J[e]], axis=-1), BODY.forearm)
        assert np.allclose(np.linalg.norm(hands[:, k] - joints[:, J[w]], axis=-1), BODY.hand)
    assert np.allclose(joints[:, J["head"]], joints[0, J["head"]])  # head and torso stay still


def test_inverse_kinematics_reaches_what_the_limits_allow():
    rng = np.random.default_rng(1)
    a = rng.uniform(LOWER, UPPER, (300, 2, 4))
    a[..., 1] = rng.uniform(0, 89, (300, 2))  # the branch IK returns (roll > 90 is the same pose pitched round)
    u, f = arm_directions(a)
    u2, f2 = arm_directions(inverse_kinematics(u, f))
    assert np.allclose(u, u2, atol=1e-6) and np.allclose(f, f2, atol=1e-3)


def test_joint_limits_are_respected():
    # the left upper arm across the body (towards -x) and its forearm folded back up along it
    across = np.array([[[-0.8, -0.6, 0.0], [0.8, -0.6, 0.0]]])
    folded = -across
    a = inverse_kinematics(across, folded)
    assert (a >= LOWER - 1e-9).all() and (a <= UPPER + 1e-9).all()
    assert np.allclose(a[0, :, 1], LIMITS_DEG["shoulder_roll"][0])  # stays in the sagittal plane
    assert np.allclose(a[0, :, 3], LIMITS_DEG["elbow_roll"][1])  # flexes no more than 90
    assert np.allclose(clamp_angles(np.full((1, 2, 4), 500.0)), np.broadcast_to(UPPER, (1, 2, 4)))
    rng = np.random.default_rng(2)
    m = lifelike(60, 0.5, 1.3, 0.0).astype(np.float64)  # large swings: beyond what the robot's elbow can do
    m[:, J["l_wrist"]] += rng.normal(0, 0.15, (60, 3))
    r = robot_motion(m, 25.0)
    assert (r.angles >= LOWER - 1e-9).all() and (r.angles <= UPPER + 1e-9).all()


def test_the_score_is_played_as_the_gesturebot_plays_it():
    from tgt_dataset.motion.laban import state_code
    from tgt_dataset.motion.scores import Score

    rn, ph = state_code("Right", "Normal"), state_code("Place", "High")
    fn, pl = state_code("Forward", "Normal"), state_code("Place", "Low")
    # laban.LIMBS order: right elbow, right wrist, left elbow, left wrist; arms down, then a pose at 1 s
    score = Score.from_states("t", [0.0, 1000.0], [[pl, pl, pl, pl], [rn, rn, fn, ph]])
    times, targets = score_angles(score)
    assert np.allclose(times, np.arange(0, 1001, 100))  # every keyframe and 10 samples a second between
    assert np.allclose(score_sample_times([0.0, 250.0]), [0, 100, 200, 250])
    left, right = targets[-1]
    assert abs(left[0] - 90) < 1e-6 and abs(left[1]) < 1e-6 and abs(left[3] - 85) < 1e-6  # forward, forearm up
    assert abs(right[1] - 90) < 1e-6 and abs(right[3]) < 1e-6  # out to the side, straight
    # Place Low: hanging, 5 degrees off towards the next keyframe's direction (the right arm's: to the right)
    assert np.allclose(targets[0, :, 3], 0, atol=1e-6) and np.allclose(targets[0, 1, :2], [0, 5], atol=1e-6)
    assert abs(targets[0, 0, 0] - 5) < 1e-6  # the left's: forward
    # the servos move linearly between targets, and hold after the last
    mid = servo_motion(times, targets, np.array([50.0, 1500.0]))
    assert np.allclose(mid[0], (targets[0] + targets[1]) / 2) and np.allclose(mid[1], targets[-1])


def test_robot_motion_follows_the_motion():
    from library_build.generate import rest_pose
    from evaluation.study.render import figure_bone_lengths

    rest = rest_pose(figure_bone_lengths()).astype(np.float64)
    m = np.repeat(rest[None], 50, axis=0)
    # from frame 25 the left arm points straight forward
    sh = m[:, J["l_shoulder"]]
    m[25:, J["l_elbow"]] = sh[25:] + [0, 0, 0.29]
    m[25:, J["l_wrist"]] = sh[25:] + [0, 0, 0.55]
    r = robot_motion(m, 25.0)
    assert r.joints.shape == (50, 13, 3) and r.hands.shape == (50, 2, 3)
    el = r.joints[:, J["l_elbow"]] - r.joints[:, J["l_shoulder"]]
    assert el[0, 1] < -0.2 and el[-1, 2] > 0.25  # down at the start, forward at the end
    assert r.joints[-1, J["r_elbow"], 1] < r.joints[-1, J["r_shoulder"], 1] - 0.2  # the right arm stays down


def test_is_robot_study():
    assert is_robot_study(["ours", "robot"]) and is_robot_study(("ours_paper", "robot"))
    assert is_robot_study("[ours, robot]") and not is_robot_study("[ground_truth,robot]")
    assert not is_robot_study(["ground_truth", "ours", "random", "robot"]) and not is_robot_study(["ours", "random"])


def _mask(frame):
    from evaluation.study.render import _backdrop

    return np.abs(frame.astype(int) - _backdrop(frame.shape[0]).astype(int)).sum(-1) > 30


def test_robot_silhouette_is_not_the_avatars():
    from evaluation.study.render import Camera, on_figure, render_body_frames
    from evaluation.study.robot_render import render_robot_frames

    m = on_figure(lifelike(10, 0.1, 1.0, 0))
    cam = Camera(size=96)
    avatar = render_body_frames(m, cam)
    r = robot_motion(m, 25.0)
    robot = render_robot_frames(r.joints, r.hands, cam)
    assert robot.shape == avatar.shape and robot.dtype == np.uint8
    a, b = _mask(avatar[0]), _mask(robot[0])
    assert b.sum() > 0.05 * b.size
    assert (a & b).sum() / (a | b).sum() < 0.9  # another body: box torso and head, a base (IoU about 0.8)


def _frames(path):
    import cv2

    cap = cv2.VideoCapture(str(path))
    out = []
    while True:
        ok, f = cap.read()
        if not ok:
            break
        out.append(f)
    cap.release()
    return np.array(out)


def test_study_export_on_the_robot_figure(study_inputs, parallel_study, tmp_path, capsys):
    from tgt_dataset.cli import run

    out = tmp_path / "robot_study"
    run(export_args(study_inputs, out, extra=["figure=robot"], segments=4))
    key = json.loads((out / "private" / "key.json").read_text())
    assert key["figure"] == "robot" and "robot figure" in (out / "README.md").read_text()
    avatar_key = json.loads((parallel_study / "private" / "key.json").read_text())
    item = key["items"][0]["id"]

    def video(k, folder, system):
        sid = next(s for s, st in k["stimuli"].items() if st["item"] == item and st["system"] == system
                   and st["kind"] == "system")
        return _frames(folder / "media" / f"{sid}.mp4")

    lively, calm = video(key, out, "lively"), video(key, out, "calm")
    assert len(lively) == len(calm) > 10 and lively.shape[1:] == (48, 48, 3)
    assert np.abs(lively.astype(int) - calm.astype(int)).mean() > 1.0  # two motions, two pictures
    assert np.abs(np.diff(lively.astype(int), axis=0)).sum() > 0  # the robot moves
    on_avatar = video(avatar_key, parallel_study, "lively")
    a, b = _mask(on_avatar[0]), _mask(lively[0])
    assert (a & b).sum() / (a | b).sum() < 0.9  # not the avatar's silhouette
    import pandas as pd

    table = pd.read_csv(out / "private" / "stimuli.csv")  # the speed of what is shown: the robot's
    assert table.loc[table.system == "lively", "arm_angular_velocity"].mean() > \
        table.loc[table.system == "calm", "arm_angular_velocity"].mean()


def test_figure_must_be_known(study_inputs, tmp_path, capsys):
    from tgt_dataset.cli import main

    capsys.readouterr()
    with pytest.raises(SystemExit):
        main(export_args(study_inputs, tmp_path / "s", extra=["figure=puppet"]))
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "figure must be avatar or robot, got 'puppet'" in err
