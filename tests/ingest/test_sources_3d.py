"""Kinect CSV, Human3.6M npz: streams, units, axes, times."""

import numpy as np
import pytest

from tgt_dataset.errors import InputError
from tgt_dataset.ingest import h36m, kinect_source
from tgt_dataset.ingest.common import IngestParams
from tgt_dataset.skeletons import CANONICAL, get_skeleton
from tgt_dataset.timeseries import resample_times

K = get_skeleton("kinect_v2")


def test_kinect_frames_resample_linearly_and_confidence_takes_the_smaller():
    times = np.array([0.0, 0.030, 0.070, 0.100])
    pos = np.zeros((4, 25, 3), np.float32)
    pos[:, 0, 0] = [0.0, 3.0, 7.0, 10.0]  # x = 100 * t: linear, so resampling is exact
    pos[2, 1] = np.nan
    conf = np.ones((4, 25), np.float32)
    conf[1, 0] = 0.5
    t, p = resample_times(times, pos, fps=50)
    _, c = resample_times(times, conf, fps=50, combine="min")
    np.testing.assert_allclose(t, [0.0, 0.02, 0.04, 0.06, 0.08, 0.10])
    np.testing.assert_allclose(p[:, 0, 0], 100 * t, atol=1e-5)
    assert np.isnan(p[2:5, 1]).all() and not np.isnan(p[[0, 1, 5], 1]).any()  # 0.04-0.08 touch t=0.07
    assert c[:, 0].tolist() == [1.0, 0.5, 0.5, 0.5, 1.0, 1.0]  # 0.02-0.06 lie next to the 0.5 at 0.03


def _write_csv(path, n=40, ticks=True, state=2, trailing=True):
    rng = np.random.default_rng(0)
    t0 = 5_000_000_000 if ticks else 1000.0
    rows = []
    for i in range(n):
        stamp = t0 + (i * 333_333 + rng.integers(-20_000, 20_000) if ticks else i * 33.3333)
        vals = [f"{stamp:.0f}" if ticks else f"{stamp:.3f}"]
        for j in range(25):
            vals += [f"{0.01 * j:.4f}", f"{0.5 - 0.02 * j:.4f}", "2.5", str(state if j == 7 else 2)]
        rows.append(",".join(vals) + ("," if trailing else ""))
    path.write_text("\n".join(rows) + "\n")
    return path


@pytest.mark.parametrize("ticks", [True, False])
def test_kinect_csv_ticks_or_ms_and_states(tmp_path, ticks):
    f = _write_csv(tmp_path / "cap.csv", ticks=ticks, state=0)
    (job,) = kinect_source.list_jobs(f, IngestParams("kinect"))
    (clip,) = kinect_source.load_clips(job, IngestParams("kinect"))
    native = clip.streams["3d_native"]
    assert native.skeleton == "kinect_v2" and native.space == "camera_m" and native.fps == 30.0
    assert abs(native.n_frames - 40) <= 1 and clip.stats["recorded_frames"] == 40
    assert np.isnan(native.positions[:, K.index("handL")]).all()  # state 0: not tracked
    # Kinect x (the sensor's left) and z (away) are flipped into the project's axes
    np.testing.assert_allclose(native.positions[0, 1], [-0.01, 0.48, -2.5], atol=1e-5)
    assert len(clip.stats["original_times_ms"]) == 40
    canon = clip.streams["3d"]
    assert canon.skeleton == "canonical" and np.allclose(canon.positions[:, CANONICAL.index("pelvis")], 0)


def test_kinect_bad_row_names_file_and_row(tmp_path):
    f = _write_csv(tmp_path / "cap.csv")
    lines = f.read_text().splitlines()
    lines[5] = lines[5].replace("2.5", "x", 1)
    f.write_text("\n".join(lines) + "\n")
    with pytest.raises(InputError, match=r"cap.csv: record row 6: not a number"):
        kinect_source.load_clips(kinect_source.list_jobs(f, IngestParams("kinect"))[0], IngestParams("kinect"))


def test_real_kinect_captures(real):
    files = sorted((real / "kinect_laban" / "captures").glob("*.csv"))
    expect = {"Ges01_wavehand": 154, "Ges02_balancinghands": 161, "Ges03_drawlines": 213}
    assert [f.stem for f in files] == list(expect)
    for f in files:
        (clip,) = kinect_source.load_clips(kinect_source.list_jobs(f, IngestParams("kinect"))[0], IngestParams("kinect"))
        rec = clip.stats["recorded_frames"]
        assert rec == expect[f.stem]
        span = (clip.stats["original_times_ms"][-1] - clip.stats["original_times_ms"][0]) / 1000
        s = clip.streams["3d_native"]
        assert s.n_frames == int(np.floor(span * 30 + 1e-6)) + 1 and s.positions.shape[1:] == (25, 3)
        assert clip.segment.end == pytest.approx(s.n_frames / 30)
        assert 28 < clip.stats["recorded_fps"] < 31
        head, base = s.positions[:, K.index("head")], s.positions[:, K.index("spineBase")]
        assert (head[:, 1] > base[:, 1]).all()  # +y up
        ls, rs = s.positions[:, K.index("shoulderL")], s.positions[:, K.index("shoulderR")]
        assert np.median(ls[:, 0] - rs[:, 0]) > 0.2  # facing the sensor: the speaker's left at +x


def test_real_h36m(real):
    d = real / "mocap" / "h36m_format"
    clips = h36m.load_clips(h36m.list_jobs(d / "test_h36m_body3d.npz", IngestParams("h36m"))[0], IngestParams("h36m"))
    assert len(clips) == 4
    by_video = {c.segment.video: c for c in clips}
    c = by_video["S5_SittingDown.54138969"]
    assert c.segment.start == pytest.approx(2060 / 50) and c.segment.speaker == "S5" and c.segment.split == "train"
    s = c.streams["3d_native"]
    assert s.skeleton == "h36m_17" and s.positions.shape == (1, 17, 3) and s.fps == 50.0
    raw = np.load(d / "test_h36m_body3d.npz")
    row = list(raw["imgname"]).index(next(n for n in raw["imgname"] if "SittingDown" in n))
    np.testing.assert_allclose(s.positions[0, :, 0], raw["S"][row, :, 0], atol=1e-6)
    np.testing.assert_allclose(s.positions[0, :, 1:], -raw["S"][row, :, 1:3], atol=1e-6)  # y and z flipped
    two = c.streams["2d"]
    assert two.space == "image_px" and two.positions.shape == (1, 17, 2)
    np.testing.assert_allclose(two.positions[0], raw["part"][row, :, :2], atol=1e-4)
    canon = by_video["S1_Directions_1.54138969"].streams["3d"].positions[0]
    assert 0.5 < canon[CANONICAL.index("head"), 1] < 0.9  # a standing subject's head above the pelvis, metres
    clips24 = h36m.load_clips(h36m.list_jobs(d / "test_h36m.npz", IngestParams("h36m"))[0], IngestParams("h36m"))
    s24 = clips24[0].streams["3d_native"]
    assert s24.skeleton == "h36m_24" and s24.positions.shape[1] == 24
    assert np.isnan(s24.positions[0, get_skeleton("h36m_24").index("HeadTop")]).all()  # zeros with visibility 0
    (det,) = h36m.load_clips(h36m.list_jobs(d / "test_h36m_2d_detection.npy", IngestParams("h36m"))[0],
                             IngestParams("h36m"))
    assert det.streams["2d"].positions.shape == (4, 17, 2) and det.streams["2d"].skeleton == "h36m_17"


def test_h36m_sequence_step_and_split(tmp_path):
    names = [f"S9_Walking.55011271_{k:06d}.jpg" for k in (1, 6, 16)]
    s = np.random.default_rng(0).normal(size=(3, 17, 3))
    s = np.concatenate([s, np.ones((3, 17, 1))], axis=-1)
    np.savez(tmp_path / "seq.npz", imgname=np.array(names), S=s)
    (c,) = h36m.load_clips(h36m.list_jobs(tmp_path / "seq.npz", IngestParams("h36m"))[0], IngestParams("h36m"))
    seq = c.streams["3d_native"]
    assert seq.fps == 10.0 and seq.n_frames == 4 and np.isnan(seq.positions[2]).all()  # frame 11 absent
    assert c.segment.split == "test" and c.segment.speaker == "S9"
