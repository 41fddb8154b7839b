import numpy as np
import pytest

from tgt_dataset.errors import TgtError
from tgt_dataset.ingest.clean import (CleanParams, ClipThresholds, clean_positions, clip_filters, interpolate_gaps,
                                      normalise_2d, outlier_mask, replace_outliers, savgol_smooth)
from tgt_dataset.skeletons import get_skeleton

from .conftest import body25_person

B25 = get_skeleton("openpose_body25")


def test_interpolate_gaps_fills_interior_gaps_up_to_max_gap_only():
    p = np.arange(10, dtype=np.float32).reshape(10, 1, 1).repeat(2, axis=2)
    p[2:4] = np.nan  # gap of 2: filled
    p[5:9] = np.nan  # gap of 4: too long for max_gap=3
    p[0] = np.nan  # leading: never extrapolated
    out, filled = interpolate_gaps(p, max_gap=3)
    np.testing.assert_allclose(out[2:4, 0, 0], [2, 3])
    assert np.isnan(out[5:9]).all() and np.isnan(out[0]).all()
    assert filled[:, 0].tolist() == [False, False, True, True, False, False, False, False, False, False]


def test_interpolate_gaps_treats_a_joint_with_any_nan_coordinate_as_missing():
    p = np.zeros((3, 1, 2), np.float32)
    p[:, 0, 0] = [0, 7, 2]
    p[1, 0, 1] = np.nan
    out, filled = interpolate_gaps(p, 5)
    np.testing.assert_allclose(out[1, 0], [1, 0])
    assert filled[1, 0]


def test_outlier_spike_is_replaced_by_neighbour_mean_and_smooth_motion_is_not():
    t = np.linspace(0, 4 * np.pi, 200)
    p = np.stack([300 + 100 * np.sin(t), 200 + 50 * np.cos(t)], -1)[:, None].astype(np.float32)
    assert not outlier_mask(p, 2, 20, 1.0).any()
    q = p.copy()
    q[80, 0] += (60, -40)
    mask = outlier_mask(q, 2, 20, 1.0)
    assert mask[:, 0].tolist().count(True) == 1 and mask[80, 0]
    r = replace_outliers(q, 2, 20, 1.0)
    np.testing.assert_allclose(r[80, 0], 0.5 * (p[79, 0] + p[81, 0]), atol=1e-4)


def test_outlier_floor_protects_noise_free_still_joints():
    p = np.full((50, 1, 2), 100.0, np.float32)
    p[:, 0, 0] += np.linspace(0, 0.01, 50)  # tiny drift: spread ~0, deviation ~0
    assert not outlier_mask(p, 2, 20, 0.5).any()


def test_savgol_preserves_quadratics_and_reduces_noise_per_run():
    t = np.arange(40, dtype=np.float32)
    quad = np.stack([0.5 * t**2, 3 * t], -1)[:, None]
    np.testing.assert_allclose(savgol_smooth(quad, 5, 2), quad, atol=1e-2)
    rng = np.random.default_rng(0)
    noisy = quad + rng.normal(0, 1, quad.shape).astype(np.float32)
    noisy[20] = np.nan
    sm = savgol_smooth(noisy, 5, 2)
    assert np.isnan(sm[20]).all()
    ok = ~np.isnan(sm[:, 0, 0])
    assert np.abs(sm - quad)[ok].mean() < np.abs(noisy - quad)[ok].mean()
    with pytest.raises(TgtError, match="odd"):
        savgol_smooth(quad, 4, 2)


def test_normalise_2d_neck_origin_shoulder_unit():
    rng = np.random.default_rng(1)
    frames = np.stack([body25_person(rng, center=(500 + k, 300), scale=2.0)[:, :2] for k in range(10)])
    n = normalise_2d(frames, "openpose_body25")
    np.testing.assert_allclose(n[:, B25.index("Neck")], 0, atol=1e-6)
    ls = np.linalg.norm(n[:, B25.index("LShoulder")], axis=-1)
    rs = np.linalg.norm(n[:, B25.index("RShoulder")], axis=-1)
    assert abs(np.median(0.5 * (ls + rs)) - 1.0) < 0.02
    # the same body at another size normalises to the same shape
    small = (frames - frames[:, :1]) * 0.25 + 10
    np.testing.assert_allclose(normalise_2d(small, "openpose_body25"), n, atol=1e-3)
    with pytest.raises(TgtError, match="shoulder"):
        normalise_2d(np.full((3, 25, 2), np.nan, np.float32), "openpose_body25")


def _clip(rng, t=100, **kw):
    return np.stack([body25_person(rng, center=(640 + 30 * np.sin(k / 5), 360), **kw)[:, :2] for k in range(t)])


def test_clip_filters_keep_a_good_clip():
    keep, reasons, stats = clip_filters(_clip(np.random.default_rng(2)), "openpose_body25", n_people=np.ones(100))
    assert keep and reasons == [] and stats["frames"] == 100 and stats["back_ratio"] == 0.0


@pytest.mark.parametrize("case, word", [
    ("short", "too short"), ("crowd", "crowd"), ("back", "facing back"), ("sideways", "sideways"),
    ("small", "too small"), ("still", "still picture"), ("empty", "empty frames"), ("missing", "upper body missing"),
])
def test_each_clip_filter_states_its_reason(case, word):
    rng = np.random.default_rng(3)
    p = _clip(rng)
    people = np.ones(len(p))
    height = None
    if case == "short":
        p = p[:50]
        people = people[:50]
    elif case == "crowd":
        people[:] = 7
    elif case == "back":
        i, j = B25.index("RShoulder"), B25.index("LShoulder")
        p[:40, [i, j]] = p[:40, [j, i]]
    elif case == "sideways":
        p[:60, B25.index("Nose"), 0] = p[:60, B25.index("LShoulder"), 0] + 20
    elif case == "small":
        height = 1440  # the 160 px shoulders are under 200 px at 1440 p
    elif case == "still":
        p = np.repeat(p[:1], len(p), axis=0)
    elif case == "empty":
        p[:20] = np.nan
    elif case == "missing":
        p[:60, B25.index("LWrist")] = np.nan
    keep, reasons, stats = clip_filters(p, "openpose_body25", ClipThresholds(), n_people=people, image_height=height)
    assert not keep
    assert any(r.startswith(word) for r in reasons), reasons


def test_clean_positions_reports_what_it_changed():
    rng = np.random.default_rng(4)
    p = _clip(rng).astype(np.float32)
    p[10:13, B25.index("RWrist")] = np.nan
    p[50, B25.index("LElbow")] += 200
    out, filled, stats = clean_positions(p, CleanParams(outlier_min_px=2.0))
    assert stats["values_interpolated"] >= 3 and stats["outliers_replaced"] >= 1
    assert filled[10:13, B25.index("RWrist")].all() and filled[50, B25.index("LElbow")]
    assert abs(out[50, B25.index("LElbow"), 0] - p[49, B25.index("LElbow"), 0]) < 20
    assert not np.isnan(out[:, :8]).any()
