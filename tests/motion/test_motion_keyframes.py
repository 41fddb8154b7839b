"""Motion-energy keyframes: gap filling, smoothing, differences, the peak detector."""

import numpy as np
import pytest

from tgt_dataset.motion.keyframes import (backward_difference, fill_gaps, gaussian_kernel, motion_energy,
                                          naive_keyframes, peak_indices, smooth, total_keyframes)


def reference_peaks(data, delta=1e-6):
    """LabanEditor's alternating detector, element by element (the specification of peak_indices)."""
    mx_pos = mn_pos = 0
    mx = mn = data[0]
    out, looking_for_max, i = [], False, 0
    while i < len(data):
        if data[i] > mx:
            mx_pos, mx = i, data[i]
        if data[i] < mn:
            mn_pos, mn = i, data[i]
        if looking_for_max and data[i] < mx - delta:
            out.append(mx_pos)
            looking_for_max, i, mn, mn_pos = False, mx_pos - 1, data[mx_pos], mx_pos
        elif not looking_for_max and data[i] > mn + delta:
            looking_for_max, i, mx, mx_pos = True, mn_pos - 1, data[mn_pos], mn_pos
        i += 1
    return out


@pytest.mark.parametrize("seed", range(20))
def test_peaks_match_reference(seed):
    rng = np.random.default_rng(seed)
    kind = seed % 4
    n = int(rng.integers(2, 400))
    if kind == 0:
        x = rng.normal(size=n)
    elif kind == 1:  # plateaus and ties
        x = rng.integers(0, 4, size=n).astype(float)
    elif kind == 2:  # wiggles around delta
        x = np.cumsum(rng.normal(0, 1e-6, size=n))
    else:
        x = np.sin(np.linspace(0, 20, n)) + rng.normal(0, 1e-7, n)
    assert peak_indices(x).tolist() == reference_peaks(x.tolist())


def test_peaks_simple():
    assert peak_indices([0, 1, 0, 2, 2, 0, 1]).tolist() == [1, 3]  # ties: the first frame; no peak at the end
    assert peak_indices([3, 2, 1]).tolist() == []
    assert peak_indices([1.0]).tolist() == []
    with pytest.raises(ValueError):
        peak_indices([0.0, np.nan, 1.0])


def test_fill_gaps_time_base():
    t = np.array([0.0, 33.3, 99.9, 133.3, 253.3])  # gaps 33.3, 66.6 (one frame), 33.4, 120 (three frames)
    p = np.arange(5, dtype=float)[:, None, None] * np.ones((1, 2, 3))
    times, out, filled = fill_gaps(t, p)
    assert times.tolist() == [1 + 33 * i for i in range(9)]
    assert filled.tolist() == [False, False, True, False, False, True, True, True, False]
    np.testing.assert_allclose(out[:, 0, 0], [0, 1, 1.5, 2, 3, 3.25, 3.5, 3.75, 4])


def test_fill_gaps_thresholds():
    # 40 ms is not filled; 41..59 ms gives int(g/30) = 1 step: nothing added; 60 ms adds one
    for gap, added in ((40.0, 0), (41.0, 0), (59.9, 0), (60.0, 1), (89.9, 1), (90.0, 2)):
        times, _, filled = fill_gaps([0.0, gap], np.zeros((2, 1, 3)))
        assert filled.sum() == added, gap


def test_gaussian_kernel():
    g = gaussian_kernel(31, 5)
    assert g.shape == (31,) and abs(g.sum() - 1) < 1e-12 and g.argmax() == 15
    with pytest.raises(ValueError):
        gaussian_kernel(30, 5)


def test_smooth_replicates_edges():
    x = np.concatenate([np.zeros(10), np.ones(10)])[:, None]
    y = smooth(x, 31, 5)
    assert y.shape == x.shape and y[0, 0] < 0.05 and y[-1, 0] > 0.95
    np.testing.assert_allclose(smooth(np.ones((5, 3)), 31, 5), 1.0)


def test_backward_difference():
    t = np.array([0.0, 1.0, 3.0])
    v = backward_difference(np.array([[0.0], [2.0], [3.0]]), t)
    assert v[:, 0].tolist() == [2.0, 2.0, 0.5]


def test_energy_peaks_where_hand_stops():
    # a hand that moves, stops at frame 60, moves back: the energy peaks near the stop
    t = 1 + 33.0 * np.arange(121)
    s = np.concatenate([np.linspace(0, 1, 61) ** 1, np.linspace(1, 0, 61)[1:]])
    s = 0.5 - 0.5 * np.cos(np.pi * s)
    wr = np.stack([s, np.zeros_like(s), np.zeros_like(s)], 1)
    wl = np.zeros_like(wr)
    e = motion_energy(wl, wr, t)
    keys = total_keyframes(wl, wr, t)
    assert keys[-1] == 120
    assert any(abs(k - 60) <= 2 for k in keys[:-1])
    assert e.shape == (121,)
    assert total_keyframes(wl, wr, t, include_first=True)[0] == 0


def test_still_motion_and_naive():
    t = 1 + 33.0 * np.arange(10)
    still = np.zeros((10, 3))
    assert total_keyframes(still, still, t).tolist() == [9]
    assert naive_keyframes(4).tolist() == [0, 1, 2, 3]


def test_millisecond_capture_keeps_recorded_times():
    times, out, filled = fill_gaps([500.0, 533.0, 600.0, 633.0], np.zeros((4, 2, 3)), in_ticks=False)
    assert times.tolist() == [1, 33, 100, 133] and not filled.any() and out.shape == (4, 2, 3)


def test_repeated_times_do_not_divide_by_zero():
    v = backward_difference(np.array([[0.0], [1.0], [2.0], [4.0]]), [0.0, 1.0, 1.0, 2.0])
    assert np.isfinite(v).all()
