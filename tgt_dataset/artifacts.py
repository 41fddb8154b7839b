"""Artifact directories: parquet tables + npz pose shards + `_stage.json`, written into a temporary directory
and renamed into place, so a failed stage leaves nothing half-written; never overwritten unless asked."""

from __future__ import annotations

import errno
import io
import json
import logging
import os
import shutil
import uuid
import zipfile
from contextlib import contextmanager
from pathlib import Path

import numpy as np
import pandas as pd

from .errors import ArtifactExistsError, InputError, TgtError
from .input_guard import short, sniff_text
from .interrupts import signals_deferred
from .provenance import STAGE_FILE, file_manifest, stage_record

log = logging.getLogger(__name__)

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


@contextmanager
def open_npz(path):
    """np.load of an npz file (members are read on demand), its errors named with the file."""
    try:
        with np.load(path, allow_pickle=False) as z:
            yield z
    except FileNotFoundError:
        raise InputError(path, "file is missing")
    except (ValueError, OSError, zipfile.BadZipFile, EOFError) as e:
        raise InputError(path, f"not a readable npz file ({e})")


def load_npz(path, keep=None) -> dict[str, np.ndarray]:
    """The arrays of an npz file; with `keep`, only the keys it accepts (the others are never read)."""
    with open_npz(path) as z:
        return {k: z[k] for k in z.files if keep is None or keep(k)}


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
        # input name -> sha256 the stage computed while reading it (provenance.sha256_input's value): the
        # input is then not read a second time for `_stage.json`
        self.input_sha256: dict[str, str] = {}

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


def _input_paths(inputs: dict | None) -> list[Path]:
    """Every path named in a stage's inputs (values may be a path, a list of paths, or None)."""
    out = []
    for v in (inputs or {}).values():
        for item in (v if isinstance(v, (list, tuple)) else [v]):
            if isinstance(item, (str, os.PathLike)) and str(item) not in ("", "null", "None"):
                out.append(Path(item).expanduser().resolve())
    return out


def _foreign_files(out: Path) -> list[str]:
    """Files in an artifact folder that its `_stage.json` does not list (so a tgt stage did not write them)."""
    try:
        listed = set(json.loads((out / STAGE_FILE).read_text()).get("files", {}))
    except (OSError, ValueError, AttributeError):
        return ["<unreadable " + STAGE_FILE + ">"]
    foreign = []
    for p in sorted(out.rglob("*")):
        if p.is_dir() and not p.is_symlink():
            continue
        rel = p.relative_to(out).as_posix()
        # nested artifacts (synth's corpus/) carry their own _stage.json, which the manifest leaves out
        if rel not in listed and p.name != STAGE_FILE:
            foreign.append(rel)
    return foreign


def check_can_write(out, overwrite: bool, inputs: dict | None = None) -> Path:
    """Refuse to write `out` when that could lose something the user had.

    Without overwrite an existing `out` is refused. With it, `out` is replaced only when it is an artifact folder
    a tgt stage wrote (it carries `_stage.json` and no file that manifest does not list), and never when it is
    one of the stage's inputs or a folder above one."""
    out = Path(out)
    target = out.expanduser().resolve()
    for inp in _input_paths(inputs):
        if inp == target or target in inp.parents:
            raise TgtError(f"out={out} {'is' if inp == target else 'holds'} the input {inp}; refusing to write "
                           "there (overwrite=true never replaces an input); choose another out=")
    if not (out.exists() or out.is_symlink()):
        return out
    if not overwrite:
        raise ArtifactExistsError(out)
    if out.is_symlink() or not out.is_dir():
        raise TgtError(f"out={out} is {'a link' if out.is_symlink() else 'a file'}, not an artifact folder a tgt "
                       "stage wrote; overwrite=true only replaces such folders: remove it yourself or choose another out=")
    if not (out / STAGE_FILE).is_file():
        if not any(out.iterdir()):
            return out  # an empty folder holds nothing to lose
        raise TgtError(f"out={out} is a folder that no tgt stage wrote (no {STAGE_FILE}); overwrite=true only "
                       "replaces artifact folders: choose another out= or empty it yourself")
    foreign = _foreign_files(out)
    if foreign:
        more = f" and {len(foreign) - 3} more" if len(foreign) > 3 else ""
        raise TgtError(f"out={out} holds files its {STAGE_FILE} does not list ({', '.join(foreign[:3])}{more}); "
                       "overwrite=true would delete them: move them away or choose another out=")
    return out


_NOT_WRITABLE = (errno.EACCES, errno.EPERM, errno.EROFS)


def _not_writable(path, e: OSError | None = None) -> TgtError:
    why = os.strerror(e.errno) if e is not None and e.errno else "permission denied"
    return TgtError(f"cannot write into {path}: {why.lower()} (choose an out= in a folder you can write)")


@contextmanager
def artifact_writer(out, stage: str, *, inputs: dict | None = None, config: dict | None = None,
                    overwrite: bool = False):
    """Yield an ArtifactWriter; on success write `_stage.json` and rename into `out`; on error remove all."""
    out = check_can_write(out, overwrite, inputs).resolve()
    try:
        out.parent.mkdir(parents=True, exist_ok=True)
        if not os.access(out.parent, os.W_OK | os.X_OK):
            raise _not_writable(out.parent)
        _remove_stale_temporaries(out)
        tmp = out.parent / f".{out.name}.tmp-{os.getpid()}-{uuid.uuid4().hex[:8]}"
        tmp.mkdir()
    except OSError as e:
        if e.errno in _NOT_WRITABLE:
            raise _not_writable(e.filename or out.parent, e) from e
        raise
    writer = ArtifactWriter(tmp, stage)
    try:
        yield writer
        known = {k: v for k, v in writer.input_sha256.items() if (inputs or {}).get(k)}
        record = stage_record(stage, {k: v for k, v in (inputs or {}).items() if k not in known}, config or {},
                              writer.counts, file_manifest(tmp))
        record["inputs"].update({k: {"path": str(inputs[k]), "sha256": v} for k, v in known.items()})
        write_json(tmp / STAGE_FILE, record)
        if out.exists():
            check_can_write(out, overwrite, inputs)  # again: the folder may have changed while the stage ran
            old = out.parent / f".{out.name}.old-{uuid.uuid4().hex[:8]}"
            os.replace(out, old)
            os.replace(tmp, out)
            shutil.rmtree(old, ignore_errors=True)
        else:
            os.replace(tmp, out)
    except BaseException as e:
        with signals_deferred():  # a second Ctrl-C must not stop the clean-up half way
            shutil.rmtree(tmp, ignore_errors=True)
        if isinstance(e, OSError) and e.errno in _NOT_WRITABLE:
            raise _not_writable(e.filename or out.parent, e) from e
        raise


def _pid_alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


def _remove_stale_temporaries(out: Path) -> None:
    """Remove `.<name>.tmp-<pid>-*` folders of processes that no longer run (killed with SIGKILL, power loss)."""
    for p in out.parent.glob(f".{out.name}.tmp-*-*"):
        pid = p.name[len(f".{out.name}.tmp-"):].split("-")[0]
        if pid.isdigit() and int(pid) != os.getpid() and not _pid_alive(int(pid)) and p.is_dir():
            log.info("removing %s, left by an earlier run that was killed", p)
            shutil.rmtree(p, ignore_errors=True)


def read_stage(path) -> dict:
    p = Path(path)
    f = p / STAGE_FILE
    if not p.is_dir():
        raise InputError(p, "not an artifact directory (missing or not a folder)")
    if not f.is_file():
        raise InputError(p, f"not an artifact: no {STAGE_FILE}")
    sniff_text(f, "stage_json", expect=r"\{")  # size cap and a JSON object's start, before reading it whole
    try:
        rec = json.loads(f.read_text())
    except ValueError as e:
        raise InputError(f, f"invalid JSON ({short(e)})")
    if not isinstance(rec, dict):
        raise InputError(f, "expected a JSON object")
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
