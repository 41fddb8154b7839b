"""Provenance written as `_stage.json` into every artifact: stage, inputs with sha256, resolved config,
versions, git commit, counts, and a checksum of every file in the artifact. No wall-clock time, so the same
inputs and seed give the same bytes."""

from __future__ import annotations

import hashlib
import json
import platform
import subprocess
from importlib import metadata
from pathlib import Path

from . import __version__

STAGE_FILE = "_stage.json"
_VERSIONED = ("numpy", "pandas", "pyarrow", "scipy", "torch", "transformers", "scikit-learn", "rerun-sdk")


def sha256_file(path: Path, chunk: int = 1 << 20) -> str:
    h = hashlib.sha256()
    with open(path, "rb") as f:
        while block := f.read(chunk):
            h.update(block)
    return h.hexdigest()


def file_manifest(root: Path) -> dict[str, str]:
    """relative path -> sha256 for every file under root except the stage file itself."""
    root = Path(root)
    out = {}
    for p in sorted(root.rglob("*")):
        if p.is_file() and p.name != STAGE_FILE:
            out[p.relative_to(root).as_posix()] = sha256_file(p)
    return out


def sha256_input(path) -> str:
    """A file's sha256; an artifact's digest of its file manifest; a plain folder's digest of its files."""
    p = Path(path)
    if p.is_file():
        return sha256_file(p)
    if (p / STAGE_FILE).is_file():
        try:
            files = json.loads((p / STAGE_FILE).read_text())["files"]
        except (ValueError, KeyError, TypeError, RecursionError):
            files = file_manifest(p)
    elif p.is_dir():
        files = file_manifest(p)
    else:
        return "missing"
    return manifest_sha256(files)


def manifest_sha256(files) -> str:
    """An artifact's digest: the sha256 of its manifest's file -> sha256 entries (an overlay records its
    parent's; a changed file changes it only once the manifest is rewritten, so readers check the files too)."""
    return hashlib.sha256(json.dumps(files, sort_keys=True).encode()).hexdigest()


def package_versions() -> dict[str, str]:
    out = {"tgt": __version__, "python": platform.python_version()}
    for name in _VERSIONED:
        try:
            out[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            pass
    return out


def git_commit() -> str:
    """HEAD of the checkout tgt runs from, with "+dirty" when tracked files differ from it (the commit alone would
    then name code that did not produce the artifact); "unknown" outside a git checkout."""
    here = Path(__file__).resolve().parent
    try:
        r = subprocess.run(["git", "rev-parse", "HEAD"], cwd=here, capture_output=True, text=True, timeout=5)
        if r.returncode != 0:
            return "unknown"
        d = subprocess.run(["git", "status", "--porcelain", "--untracked-files=no"], cwd=here,
                           capture_output=True, text=True, timeout=10)
        return r.stdout.strip() + ("+dirty" if d.returncode == 0 and d.stdout.strip() else "")
    except (OSError, subprocess.SubprocessError):
        return "unknown"


def stage_record(stage: str, inputs: dict, config: dict, counts: dict, files: dict) -> dict:
    return {
        "stage": stage,
        "inputs": {k: {"path": str(v), "sha256": sha256_input(v)} for k, v in sorted(inputs.items()) if v},
        "config": config,
        "versions": package_versions(),
        "git_commit": git_commit(),
        "counts": counts,
        "files": files,
    }
