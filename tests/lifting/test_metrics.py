import numpy as np
import pytest

from tgt_dataset.errors import TgtError
from tgt_dataset.lifting.augment import rotation_matrices
from tgt_dataset.lifting.metrics import joint_errors, mpjpe, p_mpjpe, procrustes_align


def _poses(n=5, j=13, seed=0):
    return np.random.default_rng(seed).normal(0, 0.3, size=(n, j, 3))


def test_mpjpe_by_hand():
    gt = np.zeros((2, 3, 3))
    pred = gt.copy()
    pred[:, :, 0] = 0.01  # 10 mm everywhere
    pred[1, 2] = [0.03, 0.04, 0.0]  # 50 mm
    mean, per = mpjpe(pred, gt)
    assert mean == pytest.approx((5 * 0.01 + 0.05) / 6)
    np.testing.assert_allclose(per, [0.01, 0.01, 0.03])


def test_missing_and_masked_joints_are_not_scored():
    gt = np.zeros((2, 3, 3))
    pred = np.full_like(gt, 0.01)
    gt[0, 1] = np.nan
    mask = np.ones((2, 3), bool)
    mask[:, 2] = False
    e = joint_errors(pred, gt, mask)
    assert np.isnan(e[0, 1]) and np.isnan(e[:, 2]).all()
    mean, per = mpjpe(pred, gt, mask)
    assert mean == pytest.approx(np.sqrt(3) * 0.01) and np.isnan(per[2])


def test_procrustes_removes_similarity_transforms_only():
    gt = _poses()
    rot = rotation_matrices(np.random.default_rng(1).normal(size=(5, 3)), np.full(5, 0.7))
    pred = 1.3 * np.einsum("nij,nkj->nki", rot, gt) + np.array([0.2, -0.1, 0.5])
    assert mpjpe(pred, gt)[0] > 0.1
    assert p_mpjpe(pred, gt)[0] < 1e-9
    np.testing.assert_allclose(procrustes_align(pred, gt), gt, atol=1e-9)
    # a mirror image is not a rotation: it keeps an error
    mirrored = gt * np.array([-1.0, 1.0, 1.0])
    assert p_mpjpe(mirrored, gt)[0] > 0.01


def test_p_mpjpe_never_exceeds_mpjpe_and_handles_nan():
    gt = _poses(20)
    pred = gt + np.random.default_rng(2).normal(0, 0.05, gt.shape)
    gt[3, 4] = np.nan
    a, b = mpjpe(pred, gt)[0], p_mpjpe(pred, gt)[0]
    assert np.isfinite(a) and b <= a


def test_shape_mismatch_raises():
    with pytest.raises(TgtError):
        mpjpe(np.zeros((2, 3, 3)), np.zeros((2, 4, 3)))
