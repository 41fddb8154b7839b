import subprocess
import sys

import importlib

from tgt_dataset.cli import COMMANDS, CONFIG_DIR

TGT = [sys.executable, "-m", "tgt_dataset.cli"]


def run(args, cwd):
    return subprocess.run(TGT + args, cwd=cwd, capture_output=True, text=True, timeout=120)


def test_help_lists_every_command(tmp_path):
    r = run(["--help"], tmp_path)  # from an unrelated working directory
    assert r.returncode == 0
    lines = r.stdout.splitlines()
    assert [name for name in COMMANDS if not any(line.startswith(f"  {name} ") for line in lines)] == []


def test_every_command_has_its_handler_and_config():
    for name, (handler, config, help_line, _) in COMMANDS.items():
        module, func = handler.split(":")
        assert callable(getattr(importlib.import_module(module), func)), name
        assert (CONFIG_DIR / f"{config}.yaml").is_file(), name
        assert help_line, name


def test_bad_override_is_one_line(tmp_path):
    r = run(["validate", "path=/x", "nonsense_key=1"], tmp_path)
    assert r.returncode == 2
    assert len(r.stderr.strip().splitlines()) == 1 and "nonsense_key" in r.stderr
    assert "Traceback" not in r.stderr


def test_missing_input_is_one_line(tmp_path):
    r = run(["validate", str(tmp_path / "absent")], tmp_path)
    assert r.returncode == 1
    assert "Traceback" not in r.stderr + r.stdout
    assert "absent" in r.stdout + r.stderr


def test_missing_mandatory_value_is_one_line(tmp_path):
    r = run(["validate"], tmp_path)
    assert r.returncode == 2 and len(r.stderr.strip().splitlines()) == 1 and "path" in r.stderr


def test_cfg_job_prints_resolved_config(tmp_path):
    r = run(["validate", "path=/some/dir", "work=/w", "--cfg", "job"], tmp_path)
    assert r.returncode == 0 and "path: /some/dir" in r.stdout and "work: /w" in r.stdout


def test_unknown_command(tmp_path):
    r = run(["frobnicate"], tmp_path)
    assert r.returncode == 1 and "unknown command" in r.stderr


def test_command_table_is_sane():
    for name, (handler, config, help_line, _) in COMMANDS.items():
        assert ":" in handler and config and help_line
