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


def test_semicolon_layout_names_the_layout_and_the_delimiter(tmp_path):
    """The other common export: a header line of tab-separated joint names, `;` between values."""
    names = ["Timestamp"] + [f"Joint{j}_{c}" for j in range(25) for c in ("X", "Y", "Z", "State")]
    p = tmp_path / "export.csv"
    p.write_text("\t".join(names) + "\n" + "\n".join(row(t).replace(",", ";") for t in (0, 33, 66)) + "\n")
    with pytest.raises(InputError) as e:
        read_kinect_csv(p)
    msg = str(e.value)
    assert msg.startswith(f"{p}: record row 1: ") and "\n" not in msg and len(msg) < 400
    assert "header" in msg and "tab-separated" in msg and "';' between values" in msg
    assert "expected LabanEditor's layout" in msg and "','" in msg
    p.write_text("\n".join(row(t).replace(",", ";") for t in (0, 33, 66)) + "\n")  # the same without a header
    with pytest.raises(InputError, match=r"record row 1: found ';' between values; expected LabanEditor's layout"):
        read_kinect_csv(p)
    p.write_text("\n".join(row(t).replace(",", "\t") for t in (0, 33, 66)) + "\n")
    with pytest.raises(InputError, match=r"record row 1: found tabs between values; expected LabanEditor's layout"):
        read_kinect_csv(p)


def test_a_header_line_is_named(tmp_path):
    p = tmp_path / "named.csv"
    p.write_text("timestamp," + ",".join(f"j{j}" for j in range(100)) + "\n" + row(0) + "\n")
    with pytest.raises(InputError, match=r"record row 1: found a header line \('timestamp,j0,j1,.*', ','-separated names\)"):
        read_kinect_csv(p)


def test_timestamps_must_increase(tmp_path):
    p = tmp_path / "back.csv"
    p.write_text("\n".join([row(0), "", row(33), row(33)]) + "\n")
    with pytest.raises(InputError, match=r"record row 4: timestamps must increase \(row 4 is not after row 3\)"):
        read_kinect_csv(p)
