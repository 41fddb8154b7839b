import numpy as np
import pytest

from tgt_dataset.errors import TgtError
from tgt_dataset.skeletons import (CANONICAL, bvh_joint_map, canonical_to_kinect, get_skeleton,
                                   kinect_to_canonical_axes, parse_joint_name, skeleton_names, to_canonical)


@pytest.mark.parametrize("name", ["openpose_body25", "openpose_coco18", "kinect_v2", "h36m_17", "panoptic_15",
                                  "yoon_8", "canonical"])
def test_every_skeleton_is_a_tree_and_maps_to_canonical(name):
    s = get_skeleton(name)
    assert len(s.parents) == s.n_joints
    roots = [i for i, p in enumerate(s.parents) if p < 0]
    assert len(roots) == 1
    for c in CANONICAL.joint_names:
        for src in s.to_canonical.get(c, ()):
            s.index(src)  # every mapped source joint exists
    pos = np.random.default_rng(0).normal(size=(4, s.n_joints, 3)).astype(np.float32)
    out = to_canonical(pos, name)
    assert out.shape == (4, 13, 3)


def test_body25_mapping_values():
    s = get_skeleton("openpose_body25")
    pos = np.zeros((1, 25, 2), np.float32)
    pos[0, s.index("MidHip")] = [10, 20]
    pos[0, s.index("Neck")] = [10, 0]
    pos[0, s.index("LWrist")] = [3, 4]
    out = to_canonical(pos, "openpose_body25")
    np.testing.assert_allclose(out[0, CANONICAL.index("spine")], [10, 10])
    np.testing.assert_allclose(out[0, CANONICAL.index("l_wrist")], [3, 4])


def test_missing_joint_stays_nan():
    pos = np.zeros((2, 8, 2), np.float32)
    pos[1, 0] = np.nan
    out = to_canonical(pos, "yoon_8")
    assert np.isnan(out[1, CANONICAL.index("nose")]).all()
    assert np.isnan(out[:, CANONICAL.index("pelvis")]).all()  # yoon_8 has no hips


def test_mirror_pairs_found():
    pairs = dict(CANONICAL.mirror_pairs)
    assert pairs[CANONICAL.index("l_wrist")] == CANONICAL.index("r_wrist")
    assert len(get_skeleton("kinect_v2").mirror_pairs) >= 10


def test_kinect_roundtrip_and_no_nose_quirk():
    rng = np.random.default_rng(1)
    canon = rng.normal(size=(3, 13, 3)).astype(np.float32)
    k = canonical_to_kinect(canon)
    kin = get_skeleton("kinect_v2")
    back = to_canonical(kinect_to_canonical_axes(k), "kinect_v2")
    for j in ("pelvis", "spine", "neck", "head", "l_wrist", "r_elbow", "l_hip"):
        np.testing.assert_allclose(back[:, CANONICAL.index(j)], canon[:, CANONICAL.index(j)], atol=1e-6)
    # The neck slot is not the nose (the authors' converter put the nose there).
    assert not np.allclose(k[:, kin.index("neck")], k[:, kin.index("head")])


def test_unknown_skeleton():
    with pytest.raises(TgtError, match="unknown skeleton"):
        get_skeleton("smpl")
    assert "canonical" in skeleton_names()


@pytest.mark.parametrize("name, side, part", [
    ("Bip01 L UpperArm", "l", "upperarm"), ("b_r_forearm", "r", "forearm"), ("LeftArm", "l", "arm"),
    ("upperarm_l", "l", "upperarm"), ("Neck1", "", "neck1"), ("mixamorig:RightHand", "r", "hand"),
    ("LHipJoint", "", "lhipjoint"), ("lhumerus", "l", "humerus"), ("ball", "", "ball")])
def test_parse_joint_name(name, side, part):
    assert parse_joint_name(name) == (side, part)


def test_bvh_joint_map_reads_rigs_named_otherwise():
    biped = ["Bip01", "Bip01 Pelvis", "Bip01 Spine", "Bip01 Neck", "Bip01 Head", "Bip01 L Clavicle",
             "Bip01 L UpperArm", "Bip01 L Forearm", "Bip01 L Hand", "Bip01 R Clavicle", "Bip01 R UpperArm",
             "Bip01 R Forearm", "Bip01 R Hand", "Bip01 L Thigh", "Bip01 R Thigh"]
    m = bvh_joint_map(biped)
    assert m["l_shoulder"] == ("Bip01 L UpperArm",) and m["r_wrist"] == ("Bip01 R Hand",)
    assert m["pelvis"] == ("Bip01 Pelvis",) and m["l_hip"] == ("Bip01 L Thigh",) and m["neck"] == ("Bip01 Neck",)
    twh = ["b_root", "b_spine0", "b_neck0", "b_head", "b_l_shoulder", "b_l_arm", "b_l_forearm", "b_l_wrist",
           "b_r_shoulder", "b_r_arm", "b_r_forearm", "b_r_wrist", "b_l_upleg", "b_r_upleg"]
    m = bvh_joint_map(twh)
    assert m["l_shoulder"] == ("b_l_arm",) and m["r_elbow"] == ("b_r_forearm",) and m["l_wrist"] == ("b_l_wrist",)
    assert m["pelvis"] == ("b_root",) and m["r_hip"] == ("b_r_upleg",) and m["neck"] == ("b_neck0",)
    # names the list knows keep their meaning: CMU's LHipJoint starts at the pelvis, LeftUpLeg at the hip
    assert bvh_joint_map(["Hips", "LHipJoint", "LeftUpLeg", "RHipJoint", "RightUpLeg"])["l_hip"] == ("LeftUpLeg",)
