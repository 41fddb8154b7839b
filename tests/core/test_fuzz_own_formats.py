"""Readers of formats tgt writes itself but a user may hand back (a Labanotation score for `tgt laban`-side
tools, word timings beside a WAV): hostile files give one bounded line naming the file."""

import os

import pytest

from tgt_dataset.errors import InputError
from tgt_dataset.motion.scores import read_score
from tgt_dataset.speech.tts import read_word_timings_json

MB = 1 << 20
READERS = {"score": ("take.json", read_score), "word_timings": ("speech.json", read_word_timings_json)}


def _write(path, kind):
    if kind == "empty":
        path.write_bytes(b"")
    elif kind == "nul":
        path.write_bytes(b"\x00" * 4096)
    elif kind == "random":
        path.write_bytes(os.urandom(4096))
    elif kind == "oversized":
        with open(path, "wb") as f:  # sparse: no disk used
            f.write(b'{"words": [')
            f.truncate(300 * MB)
    elif kind == "huge_token":
        path.write_text('{"words": [{"word": "' + "Q" * MB + '", "start": "x' + "Q" * MB + '"}]}')
    elif kind == "wrong_layout":
        path.write_text("Timestamp;J0;J1\n1;2;3\n")
    elif kind == "deep_nesting":
        path.write_text("[" * 100_000 + "]" * 100_000)


@pytest.mark.parametrize("reader", sorted(READERS))
@pytest.mark.parametrize("kind", ["empty", "nul", "random", "oversized", "huge_token", "wrong_layout",
                                  "deep_nesting"])
def test_hostile_file_is_one_bounded_line(tmp_path, reader, kind):
    name, read = READERS[reader]
    path = tmp_path / name
    _write(path, kind)
    with pytest.raises(InputError) as e:
        read(path)
    msg = str(e.value)
    assert str(path) in msg and "\n" not in msg
    assert len(msg) <= len(str(path)) + 400, msg[:300]
    assert sorted(p.name for p in tmp_path.iterdir()) == [name]
