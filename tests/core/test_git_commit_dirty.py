"""Provenance names the code that made an artifact: `git_commit()` is HEAD, with "+dirty" when tracked files of
the checkout differ from it (model cards once named a clean commit for weights trained from uncommitted code)."""

import shutil
import subprocess
import sys
from pathlib import Path

import pytest

import tgt_dataset

pytestmark = pytest.mark.skipif(shutil.which("git") is None, reason="git is not installed")


def _git(cwd, *args):
    subprocess.run(["git", "-c", "user.email=t@t", "-c", "user.name=t", *args], cwd=cwd, check=True,
                   capture_output=True)


def _commit_of(checkout: Path) -> str:
    code = "import tgt_dataset.provenance as p; print(p.git_commit())"
    r = subprocess.run([sys.executable, "-c", code], cwd=checkout, capture_output=True, text=True, timeout=60,
                       env={"PYTHONPATH": str(checkout), "PATH": "/usr/bin:/bin"})
    assert r.returncode == 0, r.stderr
    return r.stdout.strip()


def test_a_checkout_with_changed_tracked_files_is_marked_dirty(tmp_path):
    pkg = tmp_path / "tgt_dataset"
    pkg.mkdir()
    src = Path(tgt_dataset.__file__).parent
    shutil.copy(src / "provenance.py", pkg / "provenance.py")
    (pkg / "__init__.py").write_text('__version__ = "0"\n')
    _git(tmp_path, "init", "-q")
    _git(tmp_path, "add", ".")
    _git(tmp_path, "commit", "-q", "-m", "x")
    head = subprocess.run(["git", "rev-parse", "HEAD"], cwd=tmp_path, capture_output=True, text=True).stdout.strip()
    assert _commit_of(tmp_path) == head
    (tmp_path / "notes.txt").write_text("untracked files do not change the code\n")
    assert _commit_of(tmp_path) == head
    (pkg / "__init__.py").write_text('__version__ = "1"\n')
    assert _commit_of(tmp_path) == head + "+dirty"
