import numpy as np
import pytest

from tgt_dataset.errors import TgtError
from tgt_dataset.params import build_params
from tgt_dataset.lifting.cameras import (CameraRanges, camera_to_project_axes, intrinsics, look_at, project,
                                         sample_cameras, world_to_camera)


def test_look_at_frontal_camera_by_hand():
    # At +z looking back at the origin: camera x = world x, camera y = -world y, camera z = -world z.
    r, t = look_at(np.array([0.0, 0.0, 5.0]), np.array([0.0, 0.0, 0.0]))
    np.testing.assert_allclose(r, np.diag([1.0, -1.0, -1.0]), atol=1e-12)
    np.testing.assert_allclose(t, [0.0, 0.0, 5.0], atol=1e-12)
    assert np.isclose(np.linalg.det(r), 1.0)


def test_projection_directions_and_principal_point():
    r, t = look_at(np.array([[0.0, 0.0, 4.0]]), np.array([[0.0, 0.0, 0.0]]))
    k = intrinsics(np.array([1000.0]))
    pts = np.array([[[0, 0, 0], [0.4, 0, 0], [0, 0.4, 0]]], dtype=float)  # origin, speaker's left, up
    uv, depth = project(pts, r, t, k)
    np.testing.assert_allclose(uv[0, 0], [640, 360])
    np.testing.assert_allclose(uv[0, 1], [640 + 100, 360])  # left of the speaker = right in the image
    np.testing.assert_allclose(uv[0, 2], [640, 360 - 100])  # up = smaller image y
    np.testing.assert_allclose(depth[0], 4.0)


def test_roll_turns_the_image():
    r, t = look_at(np.array([[0.0, 0.0, 4.0]]), np.zeros((1, 3)), roll=np.array([np.pi / 2]))
    uv, _ = project(np.array([[[0.4, 0.0, 0.0]]]), r, t, intrinsics(np.array([1000.0])))
    # a quarter turn moves a point on the image x axis onto the y axis
    assert abs(uv[0, 0, 0] - 640) < 1e-6 and abs(abs(uv[0, 0, 1] - 360) - 100) < 1e-6


def test_shapes_are_checked():
    with pytest.raises(TgtError, match="shape"):
        look_at(np.zeros(2), np.ones(3))
    with pytest.raises(TgtError, match="degenerate"):
        look_at(np.zeros(3), np.zeros(3))
    r, t = look_at(np.array([[0.0, 0.0, 1.0]]), np.zeros((1, 3)))
    with pytest.raises(TgtError, match="behind"):
        project(np.array([[[0.0, 0.0, 2.0]]]), r, t, intrinsics(np.array([500.0])))
    with pytest.raises(TgtError, match="positive"):
        intrinsics(np.array([0.0]))


def test_camera_axes_to_project_axes():
    np.testing.assert_allclose(camera_to_project_axes(np.array([1.0, 2.0, 3.0])), [1.0, -2.0, -3.0])
    r, t = look_at(np.array([[0.0, 0.0, 3.0]]), np.zeros((1, 3)))
    p = np.array([[[0.1, 0.2, 0.3]]])
    # seen from straight in front, camera-aligned project axes are the world axes up to the translation
    cam = camera_to_project_axes(world_to_camera(p, r, t))
    np.testing.assert_allclose(cam - camera_to_project_axes(world_to_camera(np.zeros((1, 1, 3)), r, t)), p)


def test_sampled_cameras_stay_in_their_ranges():
    ranges = CameraRanges()
    cams = sample_cameras(np.random.default_rng(0), 500, ranges)
    eye = -np.einsum("nji,nj->ni", cams.r, cams.t)  # eye = -R^T t
    horiz = np.hypot(eye[:, 0] - 0.0, eye[:, 2])
    assert horiz.min() > ranges.distance_m[0] - ranges.lateral_m[1] and horiz.max() < ranges.distance_m[1] + 0.5
    assert eye[:, 1].min() >= ranges.height_m[0] - 1e-9 and eye[:, 1].max() <= ranges.height_m[1] + 1e-9
    yaw = np.degrees(np.arctan2(eye[:, 0], eye[:, 2]))
    assert yaw.min() > ranges.yaw_deg[0] - 10 and yaw.max() < ranges.yaw_deg[1] + 10 and yaw.std() > 10
    # a body at the origin lands inside a 1280x720 image for most cameras
    uv, z = cams.project(np.array([[0.0, 0.4, 0.0]])[None].repeat(500, 0))
    inside = (uv[:, 0, 0] > 0) & (uv[:, 0, 0] < 1280) & (uv[:, 0, 1] > 0) & (uv[:, 0, 1] < 720)
    assert inside.mean() > 0.9 and (z > 1.5).all()


def test_camera_ranges_from_config_reject_bad_values():
    assert build_params(CameraRanges, {"yaw_deg": [-5, 5]}, "cameras").yaw_deg == (-5.0, 5.0)
    with pytest.raises(TgtError, match="unknown option.*zoom; accepted: .*distance_m"):
        build_params(CameraRanges, {"zoom": [1, 2]}, "cameras")
    with pytest.raises(TgtError, match="below low"):
        build_params(CameraRanges, {"distance_m": [5, 2]}, "cameras")
