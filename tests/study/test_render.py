"""The stimulus renderer: one figure for every motion (bone lengths, pelvis, neutral head), one camera, depth."""

from __future__ import annotations

import numpy as np

from evaluation.study.render import (FIGURE_BONES, Camera, fit_frames, figure_bone_lengths, on_figure,
                                     render_body_frames)
from tgt_dataset.skeletons import CANONICAL

from .conftest import lifelike


def _bones(m):
    return np.stack([np.linalg.norm(m[:, c] - m[:, p], axis=-1) for c, p in enumerate(CANONICAL.parents) if p >= 0], 1)


def test_every_motion_gets_the_same_body():
    rng = np.random.default_rng(0)
    small = lifelike(30, 0.1, 1.0, 0) * 0.8 + rng.normal(0, 0.005, (30, 13, 3))
    large = lifelike(30, 0.1, 1.0, 0) * 1.3
    large[5, 7] = np.nan  # a missing joint does not make a hole
    a, b = on_figure(small), on_figure(large)
    assert np.isfinite(b).all()
    assert np.allclose(_bones(a), _bones(b)) and np.allclose(_bones(a)[0], _bones(a)[-1])
    assert np.allclose(a[:, 0], 0) and np.allclose(b[:, 0], 0)  # pelvis fixed: one camera frames both
    lengths = figure_bone_lengths()
    assert lengths[CANONICAL.index("l_elbow")] == FIGURE_BONES["l_elbow"]


def test_neutral_head_follows_the_torso_not_the_data():
    m = lifelike(20, 0.1, 1.0, 0).astype(np.float64)
    turned = m.copy()
    turned[:, CANONICAL.index("nose"), 0] += 0.08  # the speaker looks to one side
    turned[:, CANONICAL.index("head"), 0] += 0.05
    assert np.allclose(on_figure(m)[:, 3:5], on_figure(turned)[:, 3:5])
    nose = on_figure(m)[:, CANONICAL.index("nose")] - on_figure(m)[:, CANONICAL.index("neck")]
    assert (nose[:, 2] > 0).all()  # the face looks towards the camera


def test_fit_frames_and_frames():
    m = on_figure(lifelike(10, 0.1, 1.0, 0))
    assert fit_frames(m, 4).shape[0] == 4
    held = fit_frames(m, 15)
    assert held.shape[0] == 15 and np.allclose(held[10:], m[-1])
    cam = Camera(size=64)
    frames = render_body_frames(m, cam)
    assert frames.shape == (10, 64, 64, 3) and frames.dtype == np.uint8
    assert not np.array_equal(frames[0], frames[5])  # the motion moves the picture
    over = render_body_frames(m, cam, overlay="Attention check: set this slider to 37", overlay_from=0.5)
    assert np.array_equal(over[:5], frames[:5]) and not np.array_equal(over[5:], frames[5:])


def test_depth_makes_near_limbs_larger():
    cam = Camera(size=200)
    p = np.zeros((2, 3))
    p[1, 2] = 0.4  # 40 cm nearer the camera
    _, depth, scale = cam.project(p)
    assert depth[1] > depth[0] and scale[1] > scale[0]
    uv, _, _ = cam.project(np.array([[0.2, 0.4, 0.0], [-0.2, 0.4, 0.0]]))
    assert uv[0, 0] > uv[1, 0]  # the speaker's left (+x) is the viewer's right
