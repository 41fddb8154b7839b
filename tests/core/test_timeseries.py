"""tgt_dataset.timeseries: gap filling and resampling (edges, NaN, max gap, rates up and down, length 1)."""

import numpy as np
import pytest

from tgt_dataset.timeseries import fill_gaps, resample_length, resample_rate, resample_times, sample_frames

nan = np.nan


def ramp(n, *shape, dtype=np.float64):
    """(n, *shape) with value 10 * frame + channel index: linear in time, so interpolation is exact."""
    x = np.arange(n, dtype=np.float64).reshape((n,) + (1,) * len(shape)) * 10
    return (x + np.arange(int(np.prod(shape))).reshape(shape)).astype(dtype)


# -- fill_gaps ------------------------------------------------------------------------------------------------
def test_fill_gaps_interpolates_inside_and_holds_the_ends():
    x = np.array([nan, 1.0, nan, nan, 4.0, nan])
    out, filled = fill_gaps(x)
    assert out.tolist() == [1.0, 1.0, 2.0, 3.0, 4.0, 4.0]
    assert filled.tolist() == [True, False, True, True, False, True]
    assert np.isnan(x[0])  # the input is not touched


def test_fill_gaps_leave_keeps_the_ends_missing():
    x = np.array([nan, 1.0, nan, nan, 4.0, nan])
    out, filled = fill_gaps(x, ends="leave")
    np.testing.assert_array_equal(out, [nan, 1.0, 2.0, 3.0, 4.0, nan])
    assert filled.tolist() == [False, False, True, True, False, False]


@pytest.mark.parametrize("ends", ["hold", "leave"])
def test_fill_gaps_max_gap_counts_the_whole_run(ends):
    x = np.array([0.0, nan, 2.0, nan, nan, nan, 6.0, nan, nan])
    out, filled = fill_gaps(x, max_gap=2, ends=ends)
    np.testing.assert_array_equal(out, [0.0, 1.0, 2.0, nan, nan, nan, 6.0, 6.0 if ends == "hold" else nan,
                                        6.0 if ends == "hold" else nan])
    assert filled[3:6].sum() == 0  # a 3-frame run is longer than 2: left whole, not its first 2 frames
    assert not fill_gaps(x, max_gap=0, ends=ends)[1].any()
    assert fill_gaps(x, max_gap=3, ends=ends)[1][3:6].all()


def test_fill_gaps_never_observed_and_one_frame_inputs_stay_as_they_are():
    x = np.full((4, 2, 3), nan, np.float32)
    x[:, 0] = 1.5
    out, filled = fill_gaps(x)
    assert np.isnan(out[:, 1]).all() and (out[:, 0] == 1.5).all() and not filled.any()
    one, f1 = fill_gaps(np.array([[nan, 2.0]]))
    assert np.isnan(one[0, 0]) and one[0, 1] == 2.0 and not f1.any()
    empty, f0 = fill_gaps(np.zeros((0, 3)))
    assert empty.shape == (0, 3) and f0.shape == (0, 3)


def test_fill_gaps_point_mask_fills_every_coordinate_of_a_point():
    x = ramp(5, 2, 3)
    x[2, 1, 0] = nan  # one coordinate of joint 1 missing: the whole joint counts as missing
    x[2, 1, 1] = 999.0  # and is replaced, not kept
    out, filled = fill_gaps(x, ends="leave", missing=np.isnan(x).any(-1))
    np.testing.assert_allclose(out, ramp(5, 2, 3), rtol=0, atol=1e-12)
    assert filled.shape == (5, 2) and filled.sum() == 1 and filled[2, 1]


def test_fill_gaps_keeps_float32_and_makes_other_dtypes_float64():
    x = ramp(6, 3, dtype=np.float32)
    x[2:4, 1] = nan
    out, _ = fill_gaps(x)
    assert out.dtype == np.float32
    np.testing.assert_allclose(out, ramp(6, 3), rtol=1e-6)
    assert fill_gaps(np.arange(4))[0].dtype == np.float64


def test_fill_gaps_refuses_bad_arguments():
    with pytest.raises(ValueError, match="ends"):
        fill_gaps(np.zeros(3), ends="zero")
    with pytest.raises(ValueError, match="missing mask"):
        fill_gaps(np.zeros((3, 2)), missing=np.zeros((2, 3), bool))


# -- resample_rate ----------------------------------------------------------------------------------------
@pytest.mark.parametrize("fps_in, fps_out, n_out", [(30.0, 15.0, 5), (30.0, 25.0, 8), (10.0, 25.0, 23),
                                                    (25.0, 30.0, 11)])
def test_resample_rate_down_and_up_is_linear_and_ends_at_or_before_the_last_frame(fps_in, fps_out, n_out):
    x = ramp(10, 1, 1)  # x = 10 * frame = 10 * fps_in * t
    y = resample_rate(x, fps_in, fps_out)
    assert y.shape == (n_out, 1, 1)
    np.testing.assert_allclose(y[:, 0, 0], 10 * fps_in * np.arange(n_out) / fps_out, atol=1e-9)
    assert (n_out - 1) / fps_out <= 9 / fps_in + 1e-9


def test_resample_rate_same_rate_or_one_frame_returns_the_input():
    x = ramp(10, 2)
    assert resample_rate(x, 25.0, 25.0) is x
    one = ramp(1, 2)
    assert resample_rate(one, 30.0, 25.0) is one


def test_resample_rate_nan_neighbour_leaks_only_without_exact_frames():
    x = ramp(5, 1)
    x[1] = nan  # 50 -> 25 fps: new frames fall on input frames 0, 2, 4
    np.testing.assert_array_equal(resample_rate(x, 50.0, 25.0)[:, 0], [0.0, 20.0, 40.0])
    # blended with weight 0, the NaN of frame 1 spoils frame 0's copy (the TED release writer's rule)
    assert np.isnan(resample_rate(x, 50.0, 25.0, exact_frames=False)[0, 0])


def test_resample_rate_keeps_the_dtype():
    assert resample_rate(ramp(9, 2, dtype=np.float32), 30.0, 25.0).dtype == np.float32


# -- resample_times ---------------------------------------------------------------------------------------
def test_resample_times_irregular_to_regular():
    times = np.array([0.0, 0.030, 0.070, 0.100])
    x = (100 * times)[:, None].astype(np.float32)
    t, y = resample_times(times, x, fps=50)
    np.testing.assert_allclose(t, [0.0, 0.02, 0.04, 0.06, 0.08, 0.10])
    np.testing.assert_allclose(y[:, 0], 100 * t, atol=1e-5)
    assert y.dtype == np.float32


def test_resample_times_min_and_recorded_frames_taken_as_they_are():
    times = np.array([0.0, 0.04, 0.08])
    conf = np.array([1.0, 0.5, 1.0], np.float32)
    t, c = resample_times(times, conf, fps=50, combine="min")
    assert t.size == 5 and c.tolist() == [1.0, 0.5, 0.5, 0.5, 1.0]  # 0.04 is frame 1 itself
    x = np.array([[1.0], [nan], [3.0]])
    _, y = resample_times(np.array([0.0, 0.05, 0.1]), x, fps=20)
    # on a recorded frame a missing neighbour does not leak in; 0.05 is the missing frame itself
    np.testing.assert_array_equal(y[:, 0], [1.0, nan, 3.0])


def test_resample_times_one_frame_and_repeated_times():
    t, y = resample_times(np.array([0.5]), np.array([[7.0]]), fps=30)
    assert t.tolist() == [0.5] and y.tolist() == [[7.0]]
    t, y = resample_times(np.array([0.0, 0.1, 0.1, 0.2]), np.array([0.0, 1.0, 5.0, 6.0]), fps=20)
    np.testing.assert_allclose(y, [0.0, 0.5, 5.0, 5.5, 6.0])  # no division by the zero span between them
    with pytest.raises(ValueError, match="combine"):
        resample_times(np.array([0.0, 1.0]), np.zeros(2), 10, combine="mean")


# -- resample_length / sample_frames ----------------------------------------------------------------------
@pytest.mark.parametrize("shorten", ["drop", "interpolate"])
def test_resample_length_stretches_linearly_and_keeps_the_ends(shorten):
    x = ramp(5, 2)
    y = resample_length(x, 9, shorten=shorten)
    assert y.shape == (9, 2)
    np.testing.assert_allclose(y[:, 0], np.linspace(0, 40, 9))
    assert (y[0] == x[0]).all() and (y[-1] == x[-1]).all()


def test_resample_length_shrinking_drops_or_interpolates():
    x = ramp(10, 1)
    assert resample_length(x, 4)[:, 0].tolist() == [0.0, 30.0, 60.0, 90.0]  # frames 0, 3, 6, 9
    y = resample_length(x, 5)  # positions 0, 2.25, 4.5, 6.75, 9 rounded to original frames
    assert y[:, 0].tolist() == [0.0, 20.0, 50.0, 70.0, 90.0]
    np.testing.assert_allclose(resample_length(x, 5, shorten="interpolate")[:, 0], [0.0, 22.5, 45.0, 67.5, 90.0])


def test_resample_length_edge_lengths():
    x = ramp(6, 2)
    np.testing.assert_array_equal(resample_length(x, 6), x)
    assert resample_length(x, 6) is not x
    np.testing.assert_array_equal(resample_length(x, 1), x[:1])
    assert resample_length(x, 0).shape == (0, 2) and resample_length(x, -3).shape == (0, 2)
    np.testing.assert_array_equal(resample_length(x[:1], 4), np.repeat(x[:1], 4, axis=0))


def test_resample_length_exact_frames_and_float32_arithmetic():
    x = ramp(3, 1)
    x[1] = nan
    # 3 -> 5: positions 0, 0.5, 1, 1.5, 2; only frames 0 and 2 and their copies survive the missing frame
    y = resample_length(x, 5)
    assert y[0, 0] == 0.0 and y[-1, 0] == 20.0 and np.isnan(y[1:4, 0]).all()
    z = resample_length(x, 5, exact_frames=False)
    assert np.isnan(z[0, 0])  # frame 0 blended with the missing frame 1 at weight 0
    f32 = resample_length(ramp(4, 2, dtype=np.float32), 7, shorten="interpolate", dtype=np.float32)
    assert f32.dtype == np.float32
    np.testing.assert_allclose(f32[:, 0], np.linspace(0, 30, 7), rtol=1e-6)
    with pytest.raises(ValueError, match="shorten"):
        resample_length(x, 2, shorten="cut")


def test_sample_frames_clips_positions_and_hits_frames_bit_for_bit():
    x = np.random.default_rng(0).normal(size=(4, 3)).astype(np.float32)
    y = sample_frames(x, [-1.0, 0.0, 1.5, 3.0, 7.0])
    assert (y[[0, 1]] == x[0]).all() and (y[[3, 4]] == x[3]).all()
    np.testing.assert_allclose(y[2], 0.5 * (x[1] + x[2]), rtol=1e-6)
    assert y.dtype == np.float32
