import numpy as np
import pytest

from tgt_dataset.errors import TgtError
from tgt_dataset.skeletons import (CANONICAL, canonical_to_kinect, flip_kinect_axes, get_skeleton, skeleton_names,
                                   to_canonical)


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
    back = to_canonical(flip_kinect_axes(k), "kinect_v2")
    for j in ("pelvis", "spine", "neck", "head", "l_wrist", "r_elbow", "l_hip"):
        np.testing.assert_allclose(back[:, CANONICAL.index(j)], canon[:, CANONICAL.index(j)], atol=1e-6)
    # The neck slot is not the nose (the authors' converter put the nose there).
    assert not np.allclose(k[:, kin.index("neck")], k[:, kin.index("head")])


def test_unknown_skeleton():
    with pytest.raises(TgtError, match="unknown skeleton"):
        get_skeleton("smpl")
    assert "canonical" in skeleton_names()
