"""Artifact directories: parquet tables + npz pose shards + `_stage.json`, written into a temporary directory
and renamed into place, so a failed stage leaves nothing half-written; never overwritten unless asked."""

from __future__ import annotations

import io
import json
import os
import shutil
import uuid
import zipfile
from contextlib import contextmanager
from pathlib import Path

import numpy as np
import pandas as pd

from .errors import ArtifactExistsError, InputError
from .provenance import STAGE_FILE, file_manifest, stage_record

_ZIP_EPOCH = (1980, 1, 1, 0, 0, 0)


def save_npz(path, arrays: dict[str, np.ndarray]) -> None:
    """Like np.savez_compressed but byte-for-byte deterministic (fixed zip timestamps, sorted keys)."""
    with zipfile.ZipFile(path, "w", compression=zipfile.ZIP_DEFLATED) as zf:
        for key in sorted(arrays):
            buf = io.BytesIO()
            np.lib.format.write_array(buf, np.asanyarray(arrays[key]), allow_pickle=False)
            info = zipfile.ZipInfo(key + ".npy", date_time=_ZIP_EPOCH)
            info.compress_type = zipfile.ZIP_DEFLATED
            info.external_attr = 0o644 << 16
            zf.writestr(info, buf.getvalue())


def load_npz(path) -> dict[str, np.ndarray]:
    try:
        with np.load(path, allow_pickle=False) as z:
            return {k: z[k] for k in z.files}
    except FileNotFoundError:
        raise InputError(path, "file is missing")
    except (ValueError, OSError, zipfile.BadZipFile, EOFError) as e:
        raise InputError(path, f"not a readable npz file ({e})")


def write_json(path, obj) -> None:
    Path(path).write_text(json.dumps(obj, indent=2, sort_keys=True, default=_json_default) + "\n")


def _json_default(o):
    if isinstance(o, (np.integer,)):
        return int(o)
    if isinstance(o, (np.floating,)):
        return float(o)
    if isinstance(o, np.ndarray):
        return o.tolist()
    if isinstance(o, Path):
        return str(o)
    raise TypeError(f"not JSON serialisable: {type(o)}")


class ArtifactWriter:
    """Collects an artifact's files in `self.path` (a temporary directory beside the target)."""

    def __init__(self, path: Path, stage: str):
        self.path = path
        self.stage = stage
        self.counts: dict[str, int | float] = {}

    def write_table(self, name: str, df: pd.DataFrame) -> Path:
        p = self.path / f"{name}.parquet"
        p.parent.mkdir(parents=True, exist_ok=True)
        df.reset_index(drop=True).to_parquet(p, index=False)
        return p

    def write_npz(self, relpath: str, arrays: dict[str, np.ndarray]) -> Path:
        p = self.path / relpath
        p.parent.mkdir(parents=True, exist_ok=True)
        save_npz(p, arrays)
        return p

    def write_json(self, relpath: str, obj) -> Path:
        p = self.path / relpath
        p.parent.mkdir(parents=True, exist_ok=True)
        write_json(p, obj)
        return p

    def file(self, relpath: str) -> Path:
        """A path inside the artifact for writers that make their own files (WAV, PNG, rrd)."""
        p = self.path / relpath
        p.parent.mkdir(parents=True, exist_ok=True)
        return p


def check_can_write(out, overwrite: bool) -> Path:
    out = Path(out)
    if out.exists() and not overwrite:
        raise ArtifactExistsError(out)
    return out


@contextmanager
def artifact_writer(out, stage: str, *, inputs: dict | None = None, config: dict | None = None,
                    overwrite: bool = False):
    """Yield an ArtifactWriter; on success write `_stage.json` and rename into `out`; on error remove all."""
    out = check_can_write(out, overwrite).resolve()
    out.parent.mkdir(parents=True, exist_ok=True)
    tmp = out.parent / f".{out.name}.tmp-{os.getpid()}-{uuid.uuid4().hex[:8]}"
    tmp.mkdir()
    writer = ArtifactWriter(tmp, stage)
    try:
        yield writer
        record = stage_record(stage, inputs or {}, config or {}, writer.counts, file_manifest(tmp))
        write_json(tmp / STAGE_FILE, record)
        if out.exists():
            old = out.parent / f".{out.name}.old-{uuid.uuid4().hex[:8]}"
            os.replace(out, old)
            os.replace(tmp, out)
            shutil.rmtree(old, ignore_errors=True)
        else:
            os.replace(tmp, out)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise


def read_stage(path) -> dict:
    p = Path(path)
    f = p / STAGE_FILE
    if not p.is_dir():
        raise InputError(p, "not an artifact directory (missing or not a folder)")
    if not f.is_file():
        raise InputError(p, f"not an artifact: no {STAGE_FILE}")
    try:
        rec = json.loads(f.read_text())
    except ValueError as e:
        raise InputError(f, f"invalid JSON ({e})")
    for key in ("stage", "config", "files"):
        if key not in rec:
            raise InputError(f, f"missing key {key!r}")
    return rec


def read_table(path, required: dict[str, str] | None = None) -> pd.DataFrame:
    """Read a parquet table; `required` maps column -> kind ('str', 'float', 'int', 'list', 'bool')."""
    path = Path(path)
    if not path.is_file():
        raise InputError(path, "table is missing")
    try:
        df = pd.read_parquet(path)
    except Exception as e:  # pyarrow raises several unrelated types for corrupt files
        raise InputError(path, f"not a readable parquet table ({type(e).__name__}: {str(e).splitlines()[0]})")
    for col, kind in (required or {}).items():
        if col not in df.columns:
            raise InputError(path, f"missing column {col!r}; columns are {list(df.columns)}")
        bad = _bad_rows(df[col], kind)
        if len(bad):
            raise InputError(path, f"column {col!r} expected {kind}, got {df[col].iloc[bad[0]]!r}", record=int(bad[0]))
    return df


def _bad_rows(s: pd.Series, kind: str) -> np.ndarray:
    if kind == "str":
        ok = s.map(lambda v: isinstance(v, str))
    elif kind == "float":
        ok = s.map(lambda v: isinstance(v, (float, int, np.floating, np.integer)) and not isinstance(v, bool))
    elif kind == "int":
        ok = s.map(lambda v: isinstance(v, (int, np.integer)) and not isinstance(v, bool))
    elif kind == "list":
        ok = s.map(lambda v: isinstance(v, (list, tuple, np.ndarray)))
    elif kind == "bool":
        ok = s.map(lambda v: isinstance(v, (bool, np.bool_)))
    else:
        raise ValueError(kind)
    return np.flatnonzero(~ok.to_numpy(dtype=bool))
