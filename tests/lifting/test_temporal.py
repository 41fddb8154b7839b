"""The temporal lifter, its noise, the filters and the motion measures."""

import numpy as np
import pytest
import torch

from tgt_dataset.errors import TgtError
from tgt_dataset.lifting.augment import NO_AUGMENT, Augment, augment_sequences
from tgt_dataset.lifting.cameras import CameraRanges
from tgt_dataset.lifting.data import J, prepare_clip
from tgt_dataset.lifting.lift import LiftParams, lift_clip
from tgt_dataset.lifting.metrics import mean_acceleration, mean_jerk, mpjve
from tgt_dataset.lifting.model import Lifter
from tgt_dataset.lifting.smoothing import one_euro, whittaker
from tgt_dataset.lifting.temporal import (NO_TEMPORAL_NOISE, TemporalNet, TemporalNoise, TemporalParams,
                                          bursts, normalise_sequence, project_windows, temporal_detector_2d,
                                          train_temporal)
from tgt_dataset.lifting.train import TrainParams

from tgt_dataset.testing import gesture_motion


# -- measures -----------------------------------------------------------------------------------------------
def test_jerk_and_acceleration_of_a_cubic_by_hand():
    fps = 25.0
    t = np.arange(50) / fps
    x = np.zeros((50, 1, 3))
    x[:, 0, 0] = 2.0 * t ** 3  # acceleration 12 t, jerk 12 everywhere
    assert mean_jerk(x, fps) == pytest.approx(12.0, rel=1e-6)
    acc = np.mean(np.abs(np.diff(x[:, 0, 0], 2)) * fps ** 2)
    assert mean_acceleration(x, fps) == pytest.approx(acc, rel=1e-9)
    x[10, 0, 0] = np.nan  # differences touching the gap are left out, not counted as 0
    assert mean_jerk(x, fps) == pytest.approx(12.0, rel=1e-6)


def test_mpjve_sees_jitter_that_a_constant_offset_does_not_have():
    gt = np.cumsum(np.ones((20, 2, 3)) * 0.01, axis=0)
    assert mpjve(gt + 0.05, gt) == pytest.approx(0.0, abs=1e-12)  # offset: same velocity
    jit = gt.copy()
    jit[::2, :, 0] += 0.002  # +2 mm in x every other frame: every velocity off by 2 mm/frame
    assert mpjve(jit, gt) == pytest.approx(0.002, rel=1e-6)


# -- filters ------------------------------------------------------------------------------------------------
def test_whittaker_removes_white_noise_and_fills_gaps():
    rng = np.random.default_rng(0)
    t = np.arange(200) / 25.0
    clean = np.stack([np.sin(2 * np.pi * 0.5 * t), np.cos(2 * np.pi * 0.3 * t)], -1)[:, None]
    noisy = clean + rng.normal(0, 0.05, clean.shape)
    noisy[50:60] = np.nan
    out = whittaker(noisy, lam=20.0)
    assert np.isfinite(out).all()
    err_in = np.nanmean(np.abs(noisy - clean))
    err_out = np.mean(np.abs(out - clean))
    assert err_out < 0.5 * err_in
    assert np.max(np.abs(out[50:60] - clean[50:60])) < 0.1  # the gap follows the curve
    np.testing.assert_allclose(whittaker(noisy, lam=0.0), noisy)  # lam 0: the input


def test_whittaker_trusts_confident_samples_more():
    x = np.zeros((40, 1, 1))
    x[20] = 1.0  # one spike
    w = np.ones((40, 1))
    trusted = whittaker(x, w, lam=5.0)[20, 0, 0]
    w[20] = 0.05
    doubted = whittaker(x, w, lam=5.0)[20, 0, 0]
    assert doubted < 0.5 * trusted


def test_one_euro_is_causal_and_smooths():
    rng = np.random.default_rng(1)
    x = np.cumsum(rng.normal(0, 1, (100, 2, 2)), axis=0)
    a = one_euro(x, 25.0, min_cutoff=1.0, beta=0.0)
    y = x.copy()
    y[60:] += 100.0  # the future changes
    b = one_euro(y, 25.0, min_cutoff=1.0, beta=0.0)
    np.testing.assert_allclose(a[:60], b[:60])
    assert np.abs(np.diff(a, axis=0)).mean() < np.abs(np.diff(x, axis=0)).mean()


# -- noise --------------------------------------------------------------------------------------------------
def _windows(n=4, seconds=4.0):
    return np.stack([prepare_clip(f"c{i}", "g", gesture_motion(seconds, 25.0, i), 25.0).positions
                     for i in range(n)]).astype(np.float64)


def test_bursts_have_the_asked_rate_and_length():
    b = bursts(np.random.default_rng(0), (200, 500), 0.01, 3.0)
    runs = np.diff(np.concatenate([np.zeros((200, 1)), b, np.zeros((200, 1))], axis=1).astype(int), axis=1)
    n_runs = (runs == 1).sum()
    assert 1.5 < b.sum() / n_runs < 4.0  # merged bursts make runs a little longer
    assert 0.015 < b.mean() < 0.045


def test_temporal_noise_is_correlated_drops_in_bursts_and_lowers_confidence():
    w = _windows(6)
    rng = np.random.default_rng(3)
    uv, _ = project_windows(w, rng, CameraRanges())
    clean_uv, clean_conf = temporal_detector_2d(uv, w, 25.0, rng, NO_TEMPORAL_NOISE)
    np.testing.assert_allclose(clean_uv[:, :, J("l_wrist")], uv[:, :, J("l_wrist")], atol=1e-3)
    assert (clean_conf[:, :, J("l_wrist")] == 1.0).all()
    noise = TemporalNoise(jitter=0.0, bias=0.05, blur=0.0, drop_rate=0.05, swap_rate=0.0, absent_rate=0.0,
                          face_drop_prob=0.0, upper_body_prob=0.0, clean_prob=0.0)
    noisy, conf = temporal_detector_2d(uv, w, 25.0, np.random.default_rng(4), noise)
    err = noisy[..., 0] - uv[..., 0]
    e = err[:, :, J("l_shoulder")]  # never dropped: a full series per window
    lag1 = np.mean([np.corrcoef(r[:-1], r[1:])[0, 1] for r in e])
    assert lag1 > 0.8  # slow bias: strongly correlated from frame to frame
    miss = np.isnan(noisy[:, :, J("l_wrist"), 0])
    assert miss.any() and (conf[:, :, J("l_wrist")][miss] == 0).all()
    assert (~np.isnan(noisy[:, :, J("neck")])).all()  # the neck is not in bursts
    big = np.abs(err) > np.nanpercentile(np.abs(err), 90)
    assert np.nanmean(conf[big]) < np.nanmean(conf[~big & ~np.isnan(err)])


def test_swaps_exchange_left_and_right():
    w = _windows(2)
    uv, _ = project_windows(w, np.random.default_rng(0), CameraRanges())
    noise = TemporalNoise(jitter=0.0, bias=0.0, blur=0.0, drop_rate=0.0, swap_rate=0.2, absent_rate=0.0,
                          face_drop_prob=0.0, upper_body_prob=0.0, clean_prob=0.0)
    out, _ = temporal_detector_2d(uv, w, 25.0, np.random.default_rng(1), noise)
    swapped = np.isclose(out[:, :, J("l_wrist")], uv[:, :, J("r_wrist")], atol=1e-3).all(-1)
    assert 0.1 < swapped.mean() < 0.6


def test_sequence_augmentation_is_one_draw_per_window():
    w = _windows(3)
    aug = augment_sequences(w, np.random.default_rng(0), Augment(mirror_prob=0.0, arm_prob=1.0, free_arm_prob=0.0,
                                                                    joint_offset_m=0.0))
    # each bone is scaled by one factor per window (rotations are rigid)
    for a, b in (("l_shoulder", "l_elbow"), ("l_elbow", "l_wrist")):
        ratio = np.linalg.norm(aug[:, :, J(a)] - aug[:, :, J(b)], axis=-1) / \
            np.linalg.norm(w[:, :, J(a)] - w[:, :, J(b)], axis=-1)
        assert (ratio.std(axis=1) < 1e-9).all() and ratio.std() > 1e-4
    np.testing.assert_allclose(augment_sequences(w, np.random.default_rng(0), NO_AUGMENT), w)


def test_normalise_sequence_survives_frames_without_shoulders():
    w = _windows(1)
    uv, _ = project_windows(w, np.random.default_rng(0), CameraRanges())
    uv = uv[0].copy()
    uv[10:14, [J("neck"), J("l_shoulder"), J("r_shoulder")]] = np.nan
    norm = normalise_sequence(uv, 27)
    assert np.isfinite(norm[:, J("l_wrist")]).all()
    uv[:, [J("neck"), J("l_shoulder"), J("r_shoulder")]] = np.nan
    with pytest.raises(TgtError, match="neck-to-shoulder"):
        normalise_sequence(uv, 27)


# -- network ------------------------------------------------------------------------------------------------
@pytest.mark.parametrize("rf", [27, 81])
@pytest.mark.parametrize("causal", [False, True])
def test_receptive_field_and_causality(rf, causal):
    torch.manual_seed(0)
    net = TemporalNet(channels=8, receptive_field=rf, dropout=0.0, causal=causal).eval()
    for m in net.modules():  # a non-zero head so outputs depend on inputs
        if isinstance(m, torch.nn.Conv1d):
            torch.nn.init.normal_(m.weight)
    x = torch.randn(1, net.stem[0].in_channels, 100 + rf - 1)
    with torch.no_grad():
        y = net(x)
        assert y.shape[-1] == 100
        k = 40  # output frame k sees inputs [k, k + rf - 1] of the padded sequence
        x2 = x.clone()
        x2[:, :, k + rf:] += 5.0  # after its field
        x2[:, :, :k] += 5.0  # before its field
        assert torch.allclose(net(x2)[:, :, k], y[:, :, k], atol=1e-5)
        x3 = x.clone()
        x3[:, :, k + rf - 1] += 5.0  # its last input: the current frame when causal, the future when centred
        assert not torch.allclose(net(x3)[:, :, k], y[:, :, k], atol=1e-5)


def test_receptive_field_must_be_a_power_of_three():
    with pytest.raises(TgtError, match="receptive_field"):
        TemporalNet(receptive_field=30)


@pytest.fixture(scope="module")
def temporal_lifter():
    torch.set_num_threads(1)
    clips = [prepare_clip(f"c{i}", f"g{i}", gesture_motion(8.0, 25.0, i, 0.9 + 0.05 * i), 25.0) for i in range(4)]
    params = TrainParams(steps_per_epoch=40, max_epochs=3, patience=2, stat_poses=1500, batch_size=16,
                         device="cpu", seed=0)
    lifter, history = train_temporal(clips[:3], clips[3:], params, TemporalParams(channels=32, chunk=8),
                                     CameraRanges(), TemporalNoise(), Augment(), progress=False)
    return lifter, history


def test_temporal_lifter_learns_and_round_trips(temporal_lifter, tmp_path):
    lifter, history = temporal_lifter
    assert history["val_mpjpe_mm"][-1] < history["val_mpjpe_mm"][0] + 1e-6 or history["best_epoch"] >= 1
    assert history["best_val_mpjpe_mm"] < 150
    lifter.save(tmp_path)
    again = Lifter.load(tmp_path, "cpu")
    assert again.temporal and again.arch == lifter.arch
    w = _windows(1)
    uv, _ = project_windows(w, np.random.default_rng(0), CameraRanges())
    uv, conf = temporal_detector_2d(uv, w, 25.0, np.random.default_rng(1), TemporalNoise())
    np.testing.assert_allclose(again.predict_sequence(uv[0], conf[0]), lifter.predict_sequence(uv[0], conf[0]),
                               atol=1e-5)


def test_temporal_lift_clip_lifts_every_frame_of_a_gappy_clip(temporal_lifter):
    lifter, _ = temporal_lifter
    w = _windows(1, seconds=6.0)
    uv, _ = project_windows(w, np.random.default_rng(2), CameraRanges())
    uv = uv[0].astype(np.float64)
    uv[30:33] = np.nan  # the speaker not detected for 3 frames
    conf = np.where(np.isnan(uv).any(-1), 0.0, 0.8)
    for p in (LiftParams(), LiftParams(smooth_3d="whittaker"), LiftParams(smooth_2d="one_euro", smooth_3d="none")):
        res = lift_clip(lifter, uv, conf, p, fps=25.0)
        assert np.isfinite(res.positions).all() and res.report["lost_frames"] == 0
        assert res.filled[30:33].all()
    with pytest.raises(TgtError, match="smooth_3d"):
        LiftParams(smooth_3d="kalman9")
