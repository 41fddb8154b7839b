"""BVH joint names to canonical joints (tgt_dataset/ingest/bvh_names.py)."""

import pytest

from tgt_dataset.ingest.bvh_names import bvh_joint_map, parse_joint_name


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
