import numpy as np
import pytest

from evaluation import metrics as M
from evaluation.fgd import FGDConfig, FGDModel, train_autoencoder, windows
from tgt_dataset.skeletons import CANONICAL


def still(n=100):
    base = np.zeros((13, 3))
    base[:, 0] = np.linspace(-0.2, 0.2, 13)
    base[:, 1] = np.linspace(0, 0.6, 13)
    return np.repeat(base[None], n, axis=0)


def test_acceleration_and_jerk_of_known_motion():
    fps = 25.0
    t = np.arange(100) / fps
    m = still()
    m[:, :, 0] += 0.5 * 2.0 * t[:, None] ** 2  # constant acceleration 2 m/s² along x
    assert M.average_acceleration(m, fps) == pytest.approx(2.0, rel=1e-6)
    assert M.average_jerk(m, fps) == pytest.approx(0.0, abs=1e-6)
    # fps is a parameter, not a constant: the same frames at 50 fps accelerate 4x
    assert M.average_acceleration(m, 2 * fps) == pytest.approx(8.0, rel=1e-6)


def test_hellinger_bounds():
    p = np.array([1, 0, 0.0])
    assert M.hellinger(p, p) == pytest.approx(0.0)
    assert M.hellinger(p, np.array([0, 1, 0.0])) == pytest.approx(1.0)
    assert 0 < M.hellinger(p, np.array([0.5, 0.5, 0])) < 1


def test_speed_histogram_sums_to_one():
    m = still() + np.random.default_rng(0).normal(0, 0.01, size=(100, 13, 3))
    h = M.speed_histogram(m, 25)
    assert h.sum() == pytest.approx(1.0) and len(h) == len(M.SPEED_BINS) - 1


def test_beat_align_rewards_speed_minima_at_onsets():
    fps = 25
    t = np.arange(250) / fps
    m = still(250)
    w = [CANONICAL.index("l_wrist"), CANONICAL.index("r_wrist")]
    m[:, w, 1] += (0.1 * np.sin(2 * np.pi * 0.5 * t))[:, None]  # speed minima at the extremes: t = 0.5, 1.5, ...
    on = np.array([2.5, 4.5, 6.5])
    off = on + 0.5  # speed maxima (zero crossings)
    assert M.beat_align(m, fps, on) > 0.95
    assert M.beat_align(m, fps, on) > M.beat_align(m, fps, off)


def test_arm_angular_velocity_of_rotating_arm():
    fps = 25
    m = still(50)
    s, e = CANONICAL.index("l_shoulder"), CANONICAL.index("l_elbow")
    ang = np.arange(50) * 0.1  # rad per frame
    m[:, e] = m[:, s] + 0.3 * np.stack([np.cos(ang), np.sin(ang), np.zeros(50)], axis=1)
    w = M.arm_angular_velocity(m, fps)
    assert np.allclose(w[:, 0], 0.1 * fps, atol=1e-6)


def test_cca_high_for_linear_copy_low_for_noise():
    rng = np.random.default_rng(0)
    a = np.cumsum(rng.normal(size=(200, 13, 3)), axis=0) * 0.01
    assert M.canonical_correlation(a, 2 * a + 1) > 0.99
    assert M.canonical_correlation(a, rng.normal(size=a.shape)) < M.canonical_correlation(a, a + rng.normal(0, 0.001, a.shape))


def test_diversity_zero_for_still():
    assert M.diversity(still()) == pytest.approx(0.0)


def test_fgd_autoencoder_separates_distributions(tmp_path):
    rng = np.random.default_rng(0)
    t = np.arange(200)[:, None, None] / 25
    smooth = [still(200) + 0.1 * np.sin(2 * np.pi * f * t + rng.uniform(0, 6, size=(1, 13, 3)))
              for f in rng.uniform(0.3, 1.0, 12)]
    cfg = FGDConfig(epochs=3, channels=16, latent=8)
    model, losses = train_autoencoder(smooth[:8], cfg, progress=False)
    assert len(losses) == 3 and losses[-1] < losses[0]
    model.save(tmp_path)
    model = FGDModel.load(tmp_path)
    noisy = [m + rng.normal(0, 0.2, m.shape) for m in smooth[8:]]
    assert model.fgd(smooth[:8], smooth[8:]) < model.fgd(smooth[:8], noisy)
    assert windows(still(10), 32, 8).shape == (0, 32, 39)


def test_on_body_keeps_the_arms_and_drops_the_torso():
    from evaluation.stage import on_body
    from tgt_dataset.skeletons import CANONICAL

    rng = np.random.default_rng(0)
    m = rng.normal(size=(6, 13, 3))
    body = rng.normal(size=(13, 3))
    out = on_body(m, body)
    sh, el, wr = (CANONICAL.index(n) for n in ("r_shoulder", "r_elbow", "r_wrist"))
    np.testing.assert_allclose(out[:, CANONICAL.index("neck")], np.broadcast_to(body[CANONICAL.index("neck")], (6, 3)))
    np.testing.assert_allclose(out[:, wr] - out[:, sh], m[:, wr] - m[:, sh])
    np.testing.assert_allclose(out[:, el] - out[:, sh], m[:, el] - m[:, sh])


def test_fgd_ignores_a_coordinate_that_never_moves_in_its_training_motion():
    """A coordinate that is constant in the training motion (the root; a synthetic skeleton's hip height) has a
    z-score scale of 0.1 mm: a 2 mm offset there was 20 sd and decided FGD. It carries no motion to compare."""
    rng = np.random.default_rng(1)
    t = np.arange(200)[:, None, None] / 25
    moving = [still(200) + 0.1 * np.sin(2 * np.pi * f * t + rng.uniform(0, 6, size=(1, 13, 3)))
              for f in rng.uniform(0.3, 1.0, 12)]
    for m in moving:
        m[:, 0] = 0.0       # root
        m[:, 11, 1] = 0.0   # one hip's height
    model, _ = train_autoencoder(moving[:8], FGDConfig(epochs=3, channels=16, latent=8), progress=False)
    assert model.constant_features().tolist() == [0, 1, 2, 34]
    shifted = [m.copy() for m in moving[8:]]
    for m in shifted:
        m[:, 11, 1] += 0.002  # 2 mm
    assert model.fgd(moving[:8], shifted) == pytest.approx(model.fgd(moving[:8], moving[8:]), rel=1e-6)
    bent = [m.copy() for m in moving[8:]]
    for m in bent:
        m[:, 9] += 0.2  # a moving joint 20 cm (2 sd) off still counts
    assert model.fgd(moving[:8], bent) > 1.2 * model.fgd(moving[:8], moving[8:])
