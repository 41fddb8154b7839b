"""evaluation/bootstrap.py: paired bootstrap intervals over clips, the comparisons they decide, and FGD_g /
FGD_k on a fixed number of frames."""

import numpy as np

from evaluation.bootstrap import LOWER_IS_BETTER, bootstrap, clip_stats, finite_columns, frechet, measures

FPS = 25.0


def _clips(rng, n, amp=0.1, noise=0.0, T=120):
    """n clips of a 13-joint body whose arms swing with amplitude `amp` (m), plus white noise."""
    out = []
    t = np.arange(T) / FPS
    for _ in range(n):
        base = rng.normal(0, 0.3, (13, 3))
        phase = rng.uniform(0, 2 * np.pi, (13, 3))
        freq = rng.uniform(0.5, 1.5, (13, 3))
        m = base + amp * np.sin(2 * np.pi * freq * t[:, None, None] + phase)
        out.append(m + rng.normal(0, noise, m.shape) if noise else m)
    return out


def _stats(motions, keep):
    return clip_stats(motions, FPS, None, keep)


def test_a_clearly_worse_system_loses_with_an_interval_that_excludes_zero():
    rng = np.random.default_rng(0)
    truth = _clips(rng, 20)
    close = [m + rng.normal(0, 0.002, m.shape) for m in truth]
    jittery = [m + rng.normal(0, 0.03, m.shape) for m in truth]
    keep = finite_columns(truth + close + jittery)
    gt = _stats(truth, keep)
    stats = {"close": _stats(close, keep), "jittery": _stats(jittery, keep)}
    est, comp = bootstrap(stats, gt, 200, 1, [("close", "jittery")])
    by = {c["measure"]: c for c in comp}
    for k in ("jerk_error", "acceleration_error", "speed_hellinger", "fgd_k"):
        assert by[k]["better"] == "close" and by[k]["ci95"][1] < 0, by[k]
    assert set(by) <= set(LOWER_IS_BETTER)
    lo, hi = est["ci95"]["jittery"]["jerk"]
    assert lo <= est["point"]["jittery"]["jerk"] <= hi


def test_two_systems_from_the_same_distribution_are_not_told_apart():
    rng = np.random.default_rng(1)
    truth = _clips(rng, 20)
    a, b = _clips(rng, 20), _clips(rng, 20)
    keep = finite_columns(truth + a + b)
    _, comp = bootstrap({"a": _stats(a, keep), "b": _stats(b, keep)}, _stats(truth, keep), 200, 2, [("a", "b")])
    decided = [c for c in comp if c["better"] != "neither"]
    assert len(decided) <= 1, decided  # 6 measures at 95 %: at most one by chance


def test_fgd_g_and_fgd_k_use_a_fixed_number_of_frames_of_the_drawn_clips_only():
    from evaluation.bootstrap import RAW_FRAMES, frames

    parts = [np.full((100, 2), float(k)) for k in range(50)]  # clip k's frames all hold k
    rng = np.random.default_rng(0)
    few = frames(parts, np.array([3, 7]), RAW_FRAMES, rng)  # 200 frames: drawn with replacement
    many = frames(parts, np.arange(50), RAW_FRAMES, rng)  # 5000 frames: without
    assert len(few) == len(many) == RAW_FRAMES
    assert set(np.unique(few[:, 0])) == {3.0, 7.0}
    assert len(np.unique(many[:, 0])) == 50 and np.bincount(many[:, 0].astype(int)).max() <= 100
    # a Fréchet distance of the same distribution shrinks as the sample grows: one count for every system
    g = np.random.default_rng(1)
    a, b = g.normal(0, 1, (20000, 20)), g.normal(0, 1, (20000, 20))
    assert frechet(a[:200], b[:200]) > 3 * frechet(a[:RAW_FRAMES], b[:RAW_FRAMES])


def test_the_nose_a_rig_lacks_is_left_out_of_both_sides():
    rng = np.random.default_rng(4)
    truth = _clips(rng, 3)
    bvh = [m.copy() for m in truth]
    for m in bvh:
        m[:, 4] = np.nan  # canonical joint 4: the nose
    keep = finite_columns(truth + bvh)
    assert len(keep) == 36 and not set(range(12, 15)) & set(keep)
    r = measures(_stats(bvh, keep), _stats(truth, keep), np.arange(3), np.random.default_rng(0))
    assert np.isfinite(r["fgd_g"]) and r["fgd_g"] < 0.05  # the same motion: only the frame draws differ


def test_frechet_matches_scipy_sqrtm():
    from evaluation.metrics import frechet_distance, gaussian_of

    rng = np.random.default_rng(5)
    a, b = rng.normal(0, 1, (500, 6)), rng.normal(0.3, 1.4, (400, 6))
    assert abs(frechet(a, b) - frechet_distance(*gaussian_of(a), *gaussian_of(b))) < 1e-6 * (1 + frechet(a, b))
