import json

import numpy as np
import pandas as pd
import pytest

from tgt_dataset.artifacts import artifact_writer, load_npz, read_stage, read_table, save_npz
from tgt_dataset.errors import ArtifactExistsError, InputError


def test_save_npz_is_deterministic_and_roundtrips(tmp_path):
    arrays = {"b": np.arange(6, dtype=np.float32).reshape(2, 3), "a": np.array("meta")}
    save_npz(tmp_path / "x.npz", arrays)
    save_npz(tmp_path / "y.npz", arrays)
    assert (tmp_path / "x.npz").read_bytes() == (tmp_path / "y.npz").read_bytes()
    back = load_npz(tmp_path / "x.npz")
    np.testing.assert_array_equal(back["b"], arrays["b"])
    assert str(back["a"]) == "meta"


def test_writer_is_atomic_and_records_provenance(tmp_path):
    inp = tmp_path / "in.txt"
    inp.write_text("hello")
    out = tmp_path / "art"
    with artifact_writer(out, "test", inputs={"source": inp}, config={"k": 1}) as w:
        w.write_table("t", pd.DataFrame({"a": [1, 2]}))
        w.counts["rows"] = 2
        assert not out.exists()  # nothing at the target until the stage succeeds
    rec = read_stage(out)
    assert rec["stage"] == "test" and rec["counts"] == {"rows": 2} and rec["config"] == {"k": 1}
    assert len(rec["inputs"]["source"]["sha256"]) == 64
    assert set(rec["files"]) == {"t.parquet"}


def test_failed_stage_leaves_nothing(tmp_path):
    out = tmp_path / "art"
    with pytest.raises(RuntimeError):
        with artifact_writer(out, "test") as w:
            w.write_table("t", pd.DataFrame({"a": [1]}))
            raise RuntimeError("boom")
    assert not out.exists()
    assert list(tmp_path.iterdir()) == []


def test_refuses_to_overwrite_unless_told(tmp_path):
    out = tmp_path / "art"
    with artifact_writer(out, "test") as w:
        w.write_json("a.json", {"v": 1})
    with pytest.raises(ArtifactExistsError, match="overwrite=true"):
        with artifact_writer(out, "test") as w:
            pass
    with artifact_writer(out, "test", overwrite=True) as w:
        w.write_json("a.json", {"v": 2})
    assert json.loads((out / "a.json").read_text()) == {"v": 2}
    assert sorted(p.name for p in tmp_path.iterdir()) == ["art"]


def test_read_table_names_file_column_and_record(tmp_path):
    p = tmp_path / "t.parquet"
    pd.DataFrame({"start": [0.0, "x"], "id": ["a", "b"]}, dtype=object).to_parquet(p) if False else \
        pd.DataFrame({"start": [0.0, 1.0], "id": ["a", None]}).to_parquet(p)
    with pytest.raises(InputError, match=r"t\.parquet: record 1: column 'id' expected str"):
        read_table(p, {"id": "str", "start": "float"})
    with pytest.raises(InputError, match="missing column 'end'"):
        read_table(p, {"end": "float"})
    (tmp_path / "bad.parquet").write_bytes(b"not parquet at all")
    with pytest.raises(InputError, match=r"bad\.parquet: not a readable parquet table"):
        read_table(tmp_path / "bad.parquet")


def test_read_stage_errors(tmp_path):
    with pytest.raises(InputError, match="not an artifact"):
        read_stage(tmp_path)
    (tmp_path / "_stage.json").write_text("{broken")
    with pytest.raises(InputError, match=r"_stage\.json: invalid JSON"):
        read_stage(tmp_path)
