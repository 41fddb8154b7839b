"""Time warping onto target keyframes and merging consecutive gestures."""

import numpy as np
import pytest

from tgt_dataset.motion.warp import merge_gestures, warp_to_keyframes
from tgt_dataset.timeseries import resample_length


def motion(n, j=3, seed=0):
    return np.random.default_rng(seed).normal(size=(n, j, 3)).astype(np.float32)


@pytest.mark.parametrize("src,dst", [([5, 20, 40], [3, 30, 45]), ([5, 20, 40], [10, 14, 20]),
                                     ([0, 10, 49], [0, 40, 60]), ([7], [2])])
def test_keyframes_land_exactly(src, dst):
    x = motion(50)
    y = warp_to_keyframes(x, src, dst)
    assert y.dtype == x.dtype
    for s, d in zip(src, dst):
        np.testing.assert_array_equal(y[d], x[s])
    np.testing.assert_array_equal(y[0], x[0])
    np.testing.assert_array_equal(y[-1], x[-1])


def test_lengthen_fills_linearly():
    x = np.arange(11, dtype=float)[:, None]  # 0..10
    y = warp_to_keyframes(x, [0, 10], [0, 20], n_out=21)
    np.testing.assert_allclose(y[:, 0], np.arange(21) / 2)


def test_shorten_drops_evenly_spaced_frames():
    x = np.arange(21, dtype=float)[:, None]
    y = warp_to_keyframes(x, [0, 20], [0, 10], n_out=11)
    assert set(y[:, 0]) <= set(x[:, 0])  # no new poses, only original frames
    assert y[:, 0].tolist() == list(range(0, 21, 2))


@pytest.mark.parametrize("src,dst", [([5, 20, 40], [3, 30, 45]), ([5, 20, 40], [10, 14, 20])])
def test_interpolated_shortening_keeps_keyframes_exact(src, dst):
    x = motion(50)
    y = warp_to_keyframes(x, src, dst, shorten="interpolate")
    for s, d in zip(src, dst):
        np.testing.assert_array_equal(y[d], x[s])


def test_interpolated_shortening_steps_evenly_where_dropping_does_not():
    x = np.arange(31, dtype=float)[:, None]  # a ramp: 1 unit per frame
    drop = warp_to_keyframes(x, [0, 30], [0, 13], n_out=14)
    interp = warp_to_keyframes(x, [0, 30], [0, 13], n_out=14, shorten="interpolate")
    np.testing.assert_allclose(np.diff(interp[:, 0]), 30 / 13)  # even steps: no jerk on a ramp
    assert np.ptp(np.diff(drop[:, 0])) >= 1  # dropped frames: steps of 2 and 3 frames
    with pytest.raises(ValueError, match="shorten"):
        warp_to_keyframes(x, [0, 30], [0, 13], n_out=14, shorten="skip")


def test_n_out_and_errors():
    x = motion(30)
    assert warp_to_keyframes(x, [10], [20]).shape[0] == 40  # tail kept as long as it was
    assert warp_to_keyframes(x, [10], [20], n_out=25).shape[0] == 25
    with pytest.raises(ValueError):
        warp_to_keyframes(x, [10, 5], [1, 2])
    with pytest.raises(ValueError):
        warp_to_keyframes(x, [10], [1, 2])
    assert resample_length(x, 60).shape[0] == 60


def test_merge_keeps_length_and_is_continuous():
    a = np.zeros((20, 2, 3))
    b = np.ones((30, 2, 3))
    m = merge_gestures([a, b], blend=7)
    assert m.shape[0] == 50
    np.testing.assert_array_equal(m[:20], a)
    np.testing.assert_array_equal(m[27:], b[7:])
    steps = np.abs(np.diff(m[:, 0, 0]))
    assert steps.max() == pytest.approx(1 / 8)  # the jump spread over blend + 1 steps


def test_merge_smoothing_and_rest_pose():
    a = np.zeros((20, 1, 3))
    b = np.ones((20, 1, 3))
    raw = merge_gestures([a, b], blend=3)
    smooth = merge_gestures([a, b], blend=3, sigma=2.0)
    assert np.abs(np.diff(smooth[:, 0, 0])).max() < np.abs(np.diff(raw[:, 0, 0])).max()
    rest = np.full((1, 3), 5.0)
    r = merge_gestures([a, b], blend=4, rest_pose=rest)
    assert r.shape[0] == 45 and (r[-1] == rest).all()
    with pytest.raises(ValueError):
        merge_gestures([])


def test_resample_edge_lengths():
    x = motion(10)
    assert resample_length(x, 1).shape[0] == 1 and resample_length(x, 0).shape[0] == 0
    np.testing.assert_array_equal(resample_length(x[:1], 5), np.repeat(x[:1], 5, axis=0))
    np.testing.assert_array_equal(resample_length(x, 10), x)
