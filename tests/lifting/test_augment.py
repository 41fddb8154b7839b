import numpy as np

from tgt_dataset.lifting.augment import NO_AUGMENT, Augment, augment_poses, mirror, rotation_matrices, scale_bones
from tgt_dataset.skeletons import CANONICAL

from tgt_dataset.testing import gesture_motion

J = CANONICAL.index


def _len(p, a, b):
    return np.linalg.norm(p[:, J(a)] - p[:, J(b)], axis=-1)


def test_rotation_matrices_are_rotations():
    r = rotation_matrices(np.random.default_rng(0).normal(size=(10, 3)), np.linspace(0, 3, 10))
    np.testing.assert_allclose(r @ r.transpose(0, 2, 1), np.broadcast_to(np.eye(3), r.shape), atol=1e-12)
    np.testing.assert_allclose(np.linalg.det(r), 1.0)
    z = rotation_matrices(np.array([[0.0, 0.0, 1.0]]), np.array([np.pi / 2]))
    np.testing.assert_allclose(z[0] @ [1.0, 0.0, 0.0], [0.0, 1.0, 0.0], atol=1e-12)


def test_mirror_swaps_sides_and_is_an_involution():
    p = gesture_motion(1.0, seed=1).astype(np.float64)
    m = mirror(p)
    np.testing.assert_allclose(m[:, J("l_wrist")], p[:, J("r_wrist")] * [-1, 1, 1])
    np.testing.assert_allclose(mirror(m), p)


def test_scale_bones_scales_each_bone_and_keeps_directions():
    p = gesture_motion(1.0, seed=2).astype(np.float64)
    f = np.ones((len(p), 13))
    f[:, J("l_wrist")] = 2.0
    q = scale_bones(p, f)
    np.testing.assert_allclose(_len(q, "l_wrist", "l_elbow"), 2 * _len(p, "l_wrist", "l_elbow"))
    np.testing.assert_allclose(q[:, J("r_wrist")], p[:, J("r_wrist")])
    np.testing.assert_allclose(scale_bones(p, np.ones((len(p), 13))), p)


def test_arm_reposing_keeps_bone_lengths():
    p = gesture_motion(2.0, seed=3).astype(np.float64)
    aug = Augment(mirror_prob=0.0, bone_scale=0.0, trunk_scale=0.0, body_scale=0.0, free_arm_prob=0.0, arm_prob=1.0,
                  lean_deg=0.0, joint_offset_m=0.0, neck_back_m=0.0)
    q = augment_poses(p, np.random.default_rng(0), aug)
    assert np.abs(q - p).max() > 0.05
    for a, b in (("l_elbow", "l_shoulder"), ("l_wrist", "l_elbow"), ("r_wrist", "r_elbow")):
        np.testing.assert_allclose(_len(q, a, b), _len(p, a, b), atol=1e-9)
    np.testing.assert_allclose(q[:, J("neck")], p[:, J("neck")])


def test_neck_back_moves_neck_head_and_nose_only():
    p = gesture_motion(1.0, seed=4).astype(np.float64)
    from dataclasses import replace

    q = augment_poses(p, np.random.default_rng(0), replace(NO_AUGMENT, neck_back_m=0.03))
    moved = [J("neck"), J("head"), J("nose")]
    np.testing.assert_allclose(q[:, moved, 2], p[:, moved, 2] - 0.03)
    np.testing.assert_allclose(q[:, moved, :2], p[:, moved, :2])
    rest = [j for j in range(p.shape[1]) if j not in moved]
    np.testing.assert_allclose(q[:, rest], p[:, rest])


def test_no_augment_is_identity_and_seeded():
    p = gesture_motion(1.0, seed=4).astype(np.float64)
    np.testing.assert_allclose(augment_poses(p, np.random.default_rng(0), NO_AUGMENT), p)
    a = augment_poses(p, np.random.default_rng(5), Augment())
    b = augment_poses(p, np.random.default_rng(5), Augment())
    np.testing.assert_array_equal(a, b)
    np.testing.assert_allclose(a[:, J("pelvis")], 0.0, atol=1e-12)


def test_joint_offsets_are_symmetric_and_bounded():
    from tgt_dataset.lifting.augment import offset_joints
    p = np.zeros((50, 13, 3))
    q = offset_joints(p, np.random.default_rng(0), 0.05)
    np.testing.assert_allclose(q[:, J("r_shoulder")], q[:, J("l_shoulder")] * [-1, 1, 1])
    np.testing.assert_allclose(q[:, [J("neck"), J("head"), J("pelvis")], 0], 0.0)
    assert np.abs(q[..., 1]).max() <= 0.075 + 1e-12 and np.abs(q[:, J("neck"), 1]).max() > 0.03
    assert np.abs(q[:, J("l_wrist")]).max() <= 0.3 * 0.075 + 1e-12


def test_free_arm_covers_hanging_to_overhead_with_the_same_bones():
    from tgt_dataset.lifting.augment import free_arm
    p = np.repeat(gesture_motion(0.04, seed=6).astype(np.float64), 2000, axis=0)
    q = free_arm(p, "l", np.random.default_rng(0))
    np.testing.assert_allclose(_len(q, "l_elbow", "l_shoulder"), _len(p, "l_elbow", "l_shoulder"))
    np.testing.assert_allclose(_len(q, "l_wrist", "l_elbow"), _len(p, "l_wrist", "l_elbow"))
    np.testing.assert_allclose(q[:, J("r_wrist")], p[:, J("r_wrist")])
    up = q[:, J("l_elbow")] - q[:, J("l_shoulder")]
    elev = np.degrees(np.arccos(-up[:, 1] / np.linalg.norm(up, axis=-1)))
    assert elev.min() < 20 and elev.max() > 150  # hanging ... overhead
    assert (up[:, 2] < 0).mean() > 0.1 and (up[:, 2] > 0).mean() > 0.5  # some behind the body, most in front


def _seq_windows(b=6, t=40):
    p = gesture_motion(t / 25.0 + 0.2, seed=7).astype(np.float64)[:t]
    return np.repeat(p[None], b, axis=0)


def test_moving_arms_keep_bone_lengths_move_smoothly_and_can_hang():
    from tgt_dataset.lifting.augment import moving_arms

    w = _seq_windows(200)
    q = moving_arms(w, "l", np.random.default_rng(0), rest_share=1.0, fps=25.0)
    for a, b in (("l_elbow", "l_shoulder"), ("l_wrist", "l_elbow")):
        np.testing.assert_allclose(np.linalg.norm(q[:, :, J(a)] - q[:, :, J(b)], axis=-1),
                                   np.linalg.norm(w[:, :, J(a)] - w[:, :, J(b)], axis=-1), atol=1e-9)
    others = [j for j in range(13) if j not in (J("l_elbow"), J("l_wrist"))]
    np.testing.assert_allclose(q[:, :, others], w[:, :, others])
    # rest arms hang: the elbow below the shoulder and outside the body's midline, on the left side
    assert (q[:, :, J("l_elbow"), 1] < q[:, :, J("l_shoulder"), 1]).all()
    assert (q[:, :, J("l_elbow"), 0] > 0).all()
    # they move (a swing), but smoothly: no frame-to-frame step above 0.15 m for a 25 fps window
    step = np.linalg.norm(np.diff(q[:, :, J("l_wrist")], axis=1), axis=-1)
    assert step.max() < 0.15 and np.ptp(q[:, :, J("l_wrist"), 2], axis=1).max() > 0.1
    # free arms reach above the shoulder too; the right side mirrors outwards (-x)
    f = moving_arms(w, "r", np.random.default_rng(1), rest_share=0.0, fps=25.0)
    assert (f[:, :, J("r_wrist"), 1] > f[:, :, J("r_shoulder"), 1]).any()
    r = moving_arms(w, "r", np.random.default_rng(2), rest_share=1.0, fps=25.0)
    assert (r[:, :, J("r_elbow"), 0] < 0).all()


def test_sequence_twist_turns_the_upper_body_about_the_vertical():
    from dataclasses import replace

    from tgt_dataset.lifting.augment import augment_sequences

    w = _seq_windows(20)
    q = augment_sequences(w, np.random.default_rng(0), replace(NO_AUGMENT, twist_deg=20.0), fps=25.0)
    np.testing.assert_allclose(q[..., 1], w[..., 1])  # heights unchanged
    np.testing.assert_allclose(np.linalg.norm(q[..., [0, 2]], axis=-1), np.linalg.norm(w[..., [0, 2]], axis=-1),
                               atol=1e-9)  # a turn about the vertical through the pelvis (the origin)
    ang = lambda p: np.arctan2(p[..., J("l_shoulder"), 2] - p[..., J("r_shoulder"), 2],  # noqa: E731
                               p[..., J("l_shoulder"), 0] - p[..., J("r_shoulder"), 0])
    turn = np.degrees(ang(q) - ang(w))
    assert np.abs(turn).max() <= 20.0 + 1e-6 and turn.std(axis=1).max() > 0.5  # bounded, and it oscillates
    np.testing.assert_allclose(augment_sequences(w, np.random.default_rng(0), NO_AUGMENT, fps=25.0), w)
