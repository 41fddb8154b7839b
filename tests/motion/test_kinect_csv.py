"""The Kinect v2 CSV reader."""

import numpy as np
import pytest

from tgt_dataset.errors import InputError
from tgt_dataset.ingest.kinect import read_kinect_csv


def row(t, value=0.5, state=2, trailing=True):
    fields = [str(t)] + [f"{value},{-value},{2 + value},{state}"] * 25
    return ",".join(fields) + ("," if trailing else "")


def test_ticks_trailing_comma(tmp_path):
    p = tmp_path / "take 1.csv"
    p.write_text("\n".join([row(89810293609), row(89810634305), row(89810967000, trailing=False)]) + "\n")
    cap = read_kinect_csv(p)
    assert cap.positions.shape == (3, 25, 3) and cap.positions.dtype == np.float32
    assert cap.states.dtype == np.int8 and (cap.states == 2).all()
    np.testing.assert_allclose(np.diff(cap.timestamps_ms), [34.0696, 33.2695])
    assert cap.positions[0, 0].tolist() == pytest.approx([0.5, -0.5, 2.5])


def test_milliseconds_kept(tmp_path):
    p = tmp_path / "ms.csv"
    p.write_text("\n".join([row(0), row(33), row(70)]))
    assert read_kinect_csv(p).timestamps_ms.tolist() == [0, 33, 70]


def test_bad_rows_name_file_and_row(tmp_path):
    p = tmp_path / "bad.csv"
    p.write_text("\n".join([row(0), row(33).replace("0.5", "x", 1), row(66)]))
    with pytest.raises(InputError, match=r"bad\.csv: record row 2: not a number"):
        read_kinect_csv(p)
    p.write_text("\n".join([row(0), row(33)[:100], row(66)]))
    with pytest.raises(InputError, match="record row 2: expected 101 fields"):
        read_kinect_csv(p)
    p.write_text("\n".join([row(0), row(33, state=7)]))
    with pytest.raises(InputError, match="tracking state"):
        read_kinect_csv(p)
    p.write_text("")
    with pytest.raises(InputError, match="no frames"):
        read_kinect_csv(p)


def test_truncated_last_row_dropped(tmp_path):
    p = tmp_path / "cut.csv"
    p.write_text("\n".join([row(0), row(33), row(66)[:300]]))
    assert read_kinect_csv(p).n_frames == 2
    with pytest.raises(InputError, match="record row 3"):
        read_kinect_csv(p, drop_truncated_last=False)
