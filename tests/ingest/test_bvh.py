import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from tgt_dataset.errors import InputError
from tgt_dataset.ingest.bvh import detect_unit, forward_kinematics, parse_bvh, project_axes, read_bvh
from tgt_dataset.ingest.bvh_source import list_jobs, load_clips
from tgt_dataset.ingest.common import IngestParams
from tgt_dataset.skeletons import CANONICAL, get_skeleton


def test_reader_inverts_our_writer(tmp_path):
    """Our BVH writer is checked against a standard reader (tests/export); reading its file back must give the
    same positions, every axis of rotation included."""
    from tgt_dataset.export.bvh import bvh_forward_kinematics, positions_to_rotations, rest_offsets, write_bvh

    # a rigid-bone upper body, turning about every axis and moving its forearm
    t = np.linspace(0, 3, 30)
    rest = np.zeros((13, 3))
    for j, off in enumerate([(0, 0, 0), (0, .25, 0), (0, .25, 0), (0, .2, 0), (0, .1, .08), (.18, -.03, 0),
                             (0, -.28, 0), (0, -.25, 0), (-.18, -.03, 0), (0, -.28, 0), (0, -.25, 0),
                             (.1, -.05, 0), (-.1, -.05, 0)]):
        rest[j] = off if CANONICAL.parents[j] < 0 else rest[CANONICAL.parents[j]] + np.asarray(off)
    spin = Rotation.from_rotvec(np.stack([0.4 * np.sin(t), 1.2 * np.sin(0.7 * t), 0.3 * np.cos(t)], 1))
    p = np.einsum("tij,kj->tki", spin.as_matrix(), rest)
    re, rw = CANONICAL.index("r_elbow"), CANONICAL.index("r_wrist")
    bend = np.einsum("tij,j->ti", Rotation.from_rotvec(np.outer(t, (1.0, 0, 0))).as_matrix(), (0, -.25, 0))
    p[:, rw] = p[:, re] + np.einsum("tij,tj->ti", spin.as_matrix(), bend)
    p += np.stack([0.3 * np.sin(t), 0 * t, 0.1 * t], 1)[:, None]  # move the root too
    write_bvh(tmp_path / "g.bvh", p, fps=25, scale=100.0)
    off = rest_offsets(p)
    written = bvh_forward_kinematics(off, p[:, 0], positions_to_rotations(p, off))  # what the file holds
    b = read_bvh(tmp_path / "g.bvh")
    back = forward_kinematics(b) / 100.0
    order = [b.joint_names.index(n) for n in CANONICAL.joint_names]
    np.testing.assert_allclose(back[:, order], written, atol=2e-3)  # the file keeps 4 decimals of a degree

CHAIN = """HIERARCHY
ROOT Hips
{{
  OFFSET 0 0 0
  CHANNELS 6 Xposition Yposition Zposition {order}
  JOINT Spine
  {{
    OFFSET 0 10 0
    CHANNELS 3 {order}
    JOINT Head
    {{
      OFFSET 0 5 0
      CHANNELS 3 {order}
      End Site
      {{
        OFFSET 0 1 0
      }}
    }}
  }}
}}
MOTION
Frames: {n}
Frame Time: 0.0333333
{rows}
"""


def _bvh(order="Zrotation Xrotation Yrotation", rows=("1 2 3 0 0 0 0 0 0 0 0 0",)):
    return parse_bvh(CHAIN.format(order=order, n=len(rows), rows="\n".join(rows)))


def test_rest_pose_and_root_translation():
    b = _bvh()
    assert b.joint_names == ("Hips", "Spine", "Head") and b.parents == (-1, 0, 1)  # End Site is not a joint
    p = forward_kinematics(b)[0]
    np.testing.assert_allclose(p, [[1, 2, 3], [1, 12, 3], [1, 17, 3]], atol=1e-9)


def test_rotation_order_is_the_channel_order():
    # Z 90 then X 90 (R = Rz @ Rx): the child offset (0, 5, 0) goes to Rz(Rx(0, 5, 0)) = Rz(0, 0, 5) = (0, 0, 5)
    zx = _bvh("Zrotation Xrotation Yrotation", ["0 0 0 0 0 0 90 90 0 0 0 0"])
    np.testing.assert_allclose(forward_kinematics(zx)[0, 2], [0, 10, 5], atol=1e-9)
    # X 90 then Z 90 (R = Rx @ Rz): Rx(Rz(0, 5, 0)) = Rx(-5, 0, 0) = (-5, 0, 0)
    xz = _bvh("Xrotation Zrotation Yrotation", ["0 0 0 0 0 0 90 90 0 0 0 0"])
    np.testing.assert_allclose(forward_kinematics(xz)[0, 2], [-5, 10, 0], atol=1e-9)
    # Y 90 after X 90 (R = Ry @ Rx): Ry takes +z to +x, so Ry(Rx(0, 5, 0)) = Ry(0, 0, 5) = (5, 0, 0)
    yx = _bvh("Yrotation Xrotation Zrotation", ["0 0 0 0 0 0 90 90 0 0 0 0"])
    np.testing.assert_allclose(forward_kinematics(yx)[0, 2], [5, 10, 0], atol=1e-9)
    # a rotation of the root carries the whole chain
    root = _bvh("Zrotation Xrotation Yrotation", ["0 0 0 90 0 0 0 0 0 0 0 0"])
    np.testing.assert_allclose(forward_kinematics(root)[0, 1], [-10, 0, 0], atol=1e-9)


@pytest.mark.parametrize("scale, unit", [(0.01, "m"), (1.0, "cmu"), (4.0, "inch"), (7.0, "cm"), (1000.0, "mm")])
def test_unit_from_body_size(scale, unit):
    # a 16-unit-tall chain times scale: 0.16 -> metres, 16 -> CMU units, 64 -> inches, 112 -> cm, 16000 -> mm
    text = CHAIN.format(order="Zrotation Xrotation Yrotation", n=1, rows="0 " * 12)
    text = text.replace("OFFSET 0 10 0", f"OFFSET 0 {10 * scale} 0").replace("OFFSET 0 5 0", f"OFFSET 0 {6 * scale} 0")
    assert detect_unit(parse_bvh(text)) == unit


def test_malformed_bvh_names_the_frame():
    text = CHAIN.format(order="Zrotation Xrotation Yrotation", n=1, rows="0 " * 12)
    with pytest.raises(InputError, match="'Frames: 2' but 1 motion rows"):
        parse_bvh(text.replace("Frames: 1", "Frames: 2"))
    with pytest.raises(InputError, match=r"record frame 0 \(line 24\): expected 12 channel values, got 11"):
        parse_bvh(text.replace("0 " * 12, "0 " * 11))
    with pytest.raises(InputError, match="bad CHANNELS"):
        parse_bvh(text.replace("CHANNELS 3 Zrotation", "CHANNELS 3 Wrotation", 1))


def test_axes_detect_z_up_and_backwards_rigs():
    skel = get_skeleton("h36m_17")
    rest = np.zeros((17, 3))
    rest[skel.index("Head")] = (0, 0, 1.6)  # z up
    rest[skel.index("LShoulder")] = (0, -0.2, 1.4)  # left at -y
    rest[skel.index("RShoulder")] = (0, 0.2, 1.4)
    r = project_axes(rest, skel)
    np.testing.assert_allclose(rest[skel.index("Head")] @ r.T, (0, 1.6, 0))
    np.testing.assert_allclose(rest[skel.index("LShoulder")] @ r.T, (0.2, 1.4, 0))
    assert np.isclose(np.linalg.det(r), 1.0)


@pytest.mark.parametrize("name, joints, frames, unit", [("dme_blender_example", 31, 278, "cmu"),
                                                       ("pymo_AV_8Walk_Meredith_HVHA_Rep1", 23, 1064, "inch")])
def test_real_bvh(real, name, joints, frames, unit):
    path = real / "mocap" / f"{name}.bvh"
    b = read_bvh(path)
    assert len(b.joint_names) == joints and b.n_frames == frames and abs(b.fps - 120) < 0.01
    (job,) = list_jobs(path, IngestParams("bvh"))
    (clip,) = load_clips(job, IngestParams("bvh"))
    native, canon = clip.streams["3d_native"], clip.streams["3d"]
    assert native.positions.shape == (frames, joints, 3) and native.fps == 120.0 and native.space == "camera_m"
    assert canon.positions.shape == (frames, 13, 3) and canon.skeleton == "canonical" and canon.space == "root_rel_m"
    assert clip.stats["unit"] == unit and clip.segment.end == pytest.approx(frames / 120)
    c = CANONICAL.index
    shoulders = np.linalg.norm(canon.positions[:, c("l_shoulder")] - canon.positions[:, c("r_shoulder")], axis=-1)
    assert 0.25 < np.median(shoulders) < 0.5  # metres
    assert np.median(canon.positions[:, c("head"), 1]) > 0.3  # +y is up
    assert np.allclose(canon.positions[:, c("pelvis")], 0, atol=1e-5)
    # Anatomy: an elbow only flexes forwards, so the upper arm x forearm normal points to the body's right
    # for both arms in nearly every frame (a sign error in one rotation axis once bent these arms backwards).
    rightwards = canon.positions[:, c("r_shoulder")] - canon.positions[:, c("l_shoulder")]
    for side in "lr":
        upper = canon.positions[:, c(f"{side}_elbow")] - canon.positions[:, c(f"{side}_shoulder")]
        fore = canon.positions[:, c(f"{side}_wrist")] - canon.positions[:, c(f"{side}_elbow")]
        assert ((np.cross(upper, fore) * rightwards).sum(-1) > 0).mean() > 0.8, side
    # The neck is the detector's: between the shoulders (a CMU rig's `Neck` starts at the chest; `Neck1` is it)
    mid = 0.5 * (canon.positions[:, c("l_shoulder")] + canon.positions[:, c("r_shoulder")])
    assert np.median(np.linalg.norm(canon.positions[:, c("neck")] - mid, axis=-1)) < 0.06
