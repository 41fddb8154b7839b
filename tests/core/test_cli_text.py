"""Free text and paths as a person types them (issue 14, item 8), and bounded one-line errors."""

import json
import subprocess
import sys

import pytest

from tgt_dataset.cli import MAX_MESSAGE_CHARS, _one_line, as_typed, compose_config, split_argv


@pytest.mark.parametrize("value", [
    "Hello, world.", "So I built a wall, and then...", "my talks (2)/c1", "講演の記録", "it's", "a=b", "C:\\dir\\",
    "x#y", "~/talks", "a;b & c", "tab\there",
])
def test_free_text_reaches_the_stage_unchanged(value):
    cfg = compose_config("tts", [as_typed(f"text={value}")])
    assert cfg["text"] == value


@pytest.mark.parametrize("override,expected", [
    ("talks=24", 24), ("overwrite=true", True), ("out=null", None), ("lr=1e-3", 0.001),
    ("data=[a,b]", ["a", "b"]), ("text='already, quoted'", "already, quoted"),
])
def test_typed_values_and_lists_stay_hydras(override, expected):
    assert as_typed(override) == override
    key = override.split("=")[0]
    from hydra.core.override_parser.overrides_parser import OverridesParser
    assert OverridesParser.create().parse_override(override).value() == expected, key


def test_split_argv_quotes_free_text():
    cmd, overrides, _, _ = split_argv(["generate", "text=So I built a wall, and then...", "out=my talks/c1"])
    assert cmd == "generate"
    assert overrides == ["text='So I built a wall, and then...'", "out=my talks/c1"]


def test_cli_tts_with_commas_and_a_path_with_spaces(tmp_path):
    out = tmp_path / "my talks (2)" / "hello.wav"
    r = subprocess.run([sys.executable, "-m", "tgt_dataset.cli", "tts", "text=Hello, world.", f"out={out}"],
                       capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr
    words = json.loads(out.with_suffix(".json").read_text())
    assert [w["word"] for w in words["words"]] == ["Hello", "world"] or len(words["words"]) == 2


def test_one_line_is_bounded_and_printable():
    e = ValueError("bad file: " + "\x00" * 10_000_000)
    line = _one_line(e)
    assert len(line) <= MAX_MESSAGE_CHARS and "\n" not in line and "\x00" not in line
    assert line.startswith("bad file: \\x00")


def test_numeric_warnings_go_to_the_debug_log_not_the_console():
    """In a fresh interpreter (pytest records warnings itself): what reaches stderr at INFO and at DEBUG."""
    script = (
        "import logging, sys, warnings, numpy as np\n"
        "from tgt_dataset.cli import numeric_warnings_logged\n"
        "logging.basicConfig(level=getattr(logging, sys.argv[1]))\n"
        "with numeric_warnings_logged():\n"
        "    np.mean(np.array([]))\n"  # a one-frame clip's velocity: an empty mean
        "    warnings.warn('a user-facing warning', UserWarning)\n")
    info = subprocess.run([sys.executable, "-c", script, "INFO"], capture_output=True, text=True, timeout=60)
    debug = subprocess.run([sys.executable, "-c", script, "DEBUG"], capture_output=True, text=True, timeout=60)
    assert info.returncode == 0 and debug.returncode == 0, info.stderr
    assert "Mean of empty slice" not in info.stderr and "a user-facing warning" in info.stderr
    assert "Mean of empty slice" in debug.stderr
