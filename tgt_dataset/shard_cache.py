"""The resumable shard cache of a per-video stage (ingest, lift): one entry folder per finished video.

A worker writes a video's files into a temporary folder beside its entry, adds the result record, and renames
the folder into place only when the video is complete, so an entry is whole or absent whatever kills the
worker or the driver. A rerun returns the result of an entry whose inputs are unchanged (its fingerprint)
without doing the video again. `resume_cache` keeps the cache when the run fails and removes it after success.
"""

from __future__ import annotations

import hashlib
import logging
import os
import pickle
import shutil
import uuid
from collections.abc import Callable
from contextlib import contextmanager
from pathlib import Path

log = logging.getLogger(__name__)

RESULT_FILE = "result.pkl"
_FORMAT = 1


def entry_path(cache_dir, video: str, identity: str) -> Path:
    """The entry folder of one video: its name made file-safe, plus a hash of what identifies the job."""
    safe = "".join(ch if ch.isalnum() or ch in "-_." else "_" for ch in video)[:80].lstrip(".") or "video"
    return Path(cache_dir) / f"{safe}-{hashlib.sha256(identity.encode()).hexdigest()[:12]}"


def read_entry(entry: Path, fingerprint: str, kind: type):
    """The result of a finished entry, or None when there is none or it is stale, foreign or unreadable."""
    f = entry / RESULT_FILE
    if not f.is_file():
        return None
    try:
        with open(f, "rb") as fh:
            fmt, fp, result = pickle.load(fh)  # our own file, written by run_into_entry
    except Exception:
        return None
    return result if fmt == _FORMAT and fp == fingerprint and isinstance(result, kind) else None


def run_into_entry(entry: Path, fingerprint: str, kind: type, work: Callable[[Path], object],
                   keep: Callable[[object], bool] = lambda result: True):
    """The cached result of `entry`, or work(temporary folder) -> result, renamed into place when keep(result)
    (a failed video is not cached: a rerun retries it)."""
    done = read_entry(entry, fingerprint, kind)
    if done is not None:
        return done
    tmp = entry.parent / f".{entry.name}.tmp-{os.getpid()}-{uuid.uuid4().hex[:8]}"
    tmp.mkdir()  # not parents: the cache folder is the stage's, never recreated here
    try:
        result = work(tmp)
        if not keep(result):
            return result
        with open(tmp / RESULT_FILE, "wb") as fh:
            pickle.dump((_FORMAT, fingerprint, result), fh, protocol=pickle.HIGHEST_PROTOCOL)
        if entry.exists():  # stale (its inputs changed): replaced
            shutil.rmtree(entry, ignore_errors=True)
        os.replace(tmp, entry)
        return result
    finally:
        if tmp.exists():
            shutil.rmtree(tmp, ignore_errors=True)


@contextmanager
def resume_cache(cache: Path | None):
    """The shard cache of a resumable run (None: no cache): kept when the run fails, with a warning that says how
    many videos a rerun will not redo; removed once the run has succeeded."""
    try:
        yield cache
    except BaseException:
        if cache is not None and cache.is_dir():
            kept = sum(1 for p in cache.iterdir() if not p.name.startswith("."))
            if kept:
                log.warning("%d finished video(s) kept in %s: the same command again redoes only the others",
                            kept, cache)
        raise
    if cache is not None:
        shutil.rmtree(cache, ignore_errors=True)
