"""overwrite=true replaces only an artifact folder a tgt stage wrote; never an input, a folder above one, or a
folder holding files the stage did not write (issue 14, item 1)."""

import json
import subprocess
import sys

import pytest

from tgt_dataset.artifacts import artifact_writer, check_can_write
from tgt_dataset.errors import ArtifactExistsError, TgtError

GENTLE = {"transcript": "hello big world", "words": [
    {"word": "hello", "alignedWord": "hello", "case": "success", "start": 0.1, "end": 0.4},
    {"word": "big", "alignedWord": "big", "case": "success", "start": 0.5, "end": 0.7},
    {"word": "world", "alignedWord": "world", "case": "success", "start": 0.8, "end": 1.2}]}


def _tgt(*args, cwd=None):
    return subprocess.run([sys.executable, "-m", "tgt_dataset.cli", *args], capture_output=True, text=True,
                          cwd=cwd, timeout=120)


def test_cli_ingest_into_the_inputs_folder_deletes_nothing(tmp_path):
    """The reported case: `tgt ingest source=gentle input=X/talk.json out=X overwrite=true`."""
    x = tmp_path / "X"
    x.mkdir()
    (x / "talk.json").write_text(json.dumps(GENTLE))
    (x / "notes.txt").write_text("my notes")
    r = _tgt("ingest", "source=gentle", f"input={x}/talk.json", f"out={x}", "overwrite=true", f"work={tmp_path}/w")
    assert r.returncode == 1, r.stderr
    assert "holds the input" in r.stderr and "refusing" in r.stderr
    assert r.stderr.count("\n") == 1 and "Traceback" not in r.stderr
    assert sorted(p.name for p in x.iterdir()) == ["notes.txt", "talk.json"]
    assert (x / "notes.txt").read_text() == "my notes"
    assert [p.name for p in tmp_path.iterdir() if p.name.startswith(".")] == []


def test_cli_ingest_replaces_its_own_artifact(tmp_path):
    (tmp_path / "talk.json").write_text(json.dumps(GENTLE))
    out = tmp_path / "corpus"
    for _ in range(2):
        r = _tgt("ingest", "source=gentle", f"input={tmp_path}/talk.json", f"out={out}", "overwrite=true",
                 f"work={tmp_path}/w")
        assert r.returncode == 0, r.stderr
    assert (out / "_stage.json").is_file()


def _artifact(path, files=("a.json",)):
    with artifact_writer(path, "test") as w:
        for f in files:
            w.write_json(f, {"v": 1})
    return path


def test_refuses_a_folder_no_stage_wrote(tmp_path):
    (tmp_path / "mine").mkdir()
    (tmp_path / "mine" / "thesis.tex").write_text("years of work")
    with pytest.raises(TgtError, match="no tgt stage wrote"):
        check_can_write(tmp_path / "mine", overwrite=True)
    with pytest.raises(TgtError, match="no tgt stage wrote"):
        with artifact_writer(tmp_path / "mine", "test", overwrite=True):
            pass
    assert (tmp_path / "mine" / "thesis.tex").read_text() == "years of work"


def test_refuses_an_artifact_holding_foreign_files(tmp_path):
    art = _artifact(tmp_path / "art")
    (art / "sub").mkdir()
    (art / "sub" / "added_by_hand.csv").write_text("x")
    with pytest.raises(TgtError, match=r"does not list \(sub/added_by_hand\.csv\)"):
        with artifact_writer(art, "test", overwrite=True):
            pass
    assert (art / "sub" / "added_by_hand.csv").exists()


def test_refuses_an_input_or_a_folder_above_one(tmp_path):
    art = _artifact(tmp_path / "art")
    inner = _artifact(tmp_path / "parent" / "inner")
    (tmp_path / "parent" / "_stage.json").write_text(json.dumps({"stage": "x", "config": {}, "files": {}}))
    with pytest.raises(TgtError, match="is the input"):
        check_can_write(art, True, inputs={"corpus": str(art)})
    with pytest.raises(TgtError, match="holds the input"):
        check_can_write(tmp_path / "parent", True, inputs={"data": [str(tmp_path / "z"), str(inner / "a.json")]})
    # without overwrite the input check comes first too: the message says what is wrong
    with pytest.raises(TgtError, match="is the input"):
        check_can_write(art, False, inputs={"corpus": art})


def test_replaces_its_own_artifact_and_empty_folders(tmp_path):
    art = _artifact(tmp_path / "art")
    with pytest.raises(ArtifactExistsError):
        check_can_write(art, overwrite=False)
    with artifact_writer(art, "test", overwrite=True) as w:
        w.write_json("b.json", {"v": 2})
    assert sorted(p.name for p in art.iterdir()) == ["_stage.json", "b.json"]
    (tmp_path / "empty").mkdir()
    with artifact_writer(tmp_path / "empty", "test", overwrite=True) as w:
        w.write_json("c.json", {})
    assert (tmp_path / "empty" / "c.json").is_file()


def test_refuses_a_file_or_a_link(tmp_path):
    (tmp_path / "f").write_text("data")
    with pytest.raises(TgtError, match="is a file"):
        check_can_write(tmp_path / "f", overwrite=True)
    art = _artifact(tmp_path / "art")
    (tmp_path / "link").symlink_to(art)
    with pytest.raises(TgtError, match="is a link"):
        check_can_write(tmp_path / "link", overwrite=True)


def test_stale_temporary_of_a_killed_run_is_removed(tmp_path):
    dead = subprocess.run([sys.executable, "-c", "import os; print(os.getpid())"], capture_output=True, text=True)
    stale = tmp_path / f".art.tmp-{int(dead.stdout)}-deadbeef"
    stale.mkdir()
    (stale / "half.npz").write_bytes(b"x" * 100)
    _artifact(tmp_path / "art")
    assert not stale.exists()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["art"]


@pytest.fixture
def read_only_dir(tmp_path):
    """A folder this process cannot write: chattr +i as root (root ignores permission bits), chmod otherwise."""
    import os
    ro = tmp_path / "ro"
    ro.mkdir()
    if os.geteuid() == 0:
        r = subprocess.run(["chattr", "+i", str(ro)], capture_output=True, text=True)
        if r.returncode != 0:
            pytest.skip(f"running as root and chattr +i is refused here ({r.stderr.strip()}): no read-only folder")
        yield ro
        subprocess.run(["chattr", "-i", str(ro)], check=True)
    else:
        ro.chmod(0o555)
        yield ro
        ro.chmod(0o755)


def test_read_only_folder_is_a_one_line_error(read_only_dir, tmp_path):
    with pytest.raises(TgtError, match=r"cannot write into .*ro: (permission denied|operation not permitted)"):
        with artifact_writer(read_only_dir / "art", "test"):
            pass
    (tmp_path / "talk.json").write_text(json.dumps(GENTLE))
    r = _tgt("ingest", "source=gentle", f"input={tmp_path}/talk.json", f"out={read_only_dir}/corpus",
             f"work={tmp_path}/w")
    assert r.returncode == 1 and "Traceback" not in r.stderr and r.stderr.count("tgt: error") == 1, r.stderr
    assert "cannot write into" in r.stderr
