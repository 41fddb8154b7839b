"""`tgt tts` handler and its config."""
import json
from pathlib import Path

import pytest
import soundfile as sf

from tgt_dataset.errors import TgtError
from tgt_dataset.speech import espeak
from tgt_dataset.speech.stage import tts_command
from tgt_dataset.speech.tts import read_word_timings_json

CONFIG = Path(__file__).resolve().parents[2] / "configs" / "tts.yaml"
needs_espeak = pytest.mark.skipif(not espeak.available(),
                                  reason="libespeak-ng is not installed (apt install espeak-ng)")


def cfg(tmp_path, **kw):
    base = {"text": "Hello there, how are you today?", "out": str(tmp_path / "speech.wav"), "voice": "en-us",
            "rate_wpm": 160, "pitch": 50, "work": str(tmp_path / "work"), "overwrite": False}
    base.update(kw)
    return base


def test_config_file_shape():
    text = CONFIG.read_text()
    assert text.startswith("defaults:\n  - common\n  - _self_\n")
    assert "text: ???" in text


def test_config_composes_with_hydra():
    from tgt_dataset.cli import compose_config
    c = compose_config("tts", ["text=hi"])
    assert {k: c[k] for k in ("text", "out", "voice", "rate_wpm", "pitch")} == \
        {"text": "hi", "out": "speech.wav", "voice": "en-us", "rate_wpm": 135, "pitch": 50}


@needs_espeak
def test_writes_wav_and_json(tmp_path, capsys):
    c = cfg(tmp_path)
    tts_command(c)
    wav, js = tmp_path / "speech.wav", tmp_path / "speech.json"
    info = sf.info(wav)
    words = read_word_timings_json(js)
    assert [w.text for w in words] == ["Hello", "there", "how", "are", "you", "today"]
    meta = json.loads(js.read_text())
    assert meta["sample_rate"] == info.samplerate and abs(meta["duration"] - info.duration) < 1e-3
    out = capsys.readouterr().out.strip()
    assert out.startswith(f"wrote {wav} (") and out.endswith(f"6 words) and {js}")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["speech.json", "speech.wav"]  # no temp files
    with pytest.raises(TgtError, match="already exists"):
        tts_command(c)
    tts_command(cfg(tmp_path, overwrite=True, text="Bye"))
    assert len(read_word_timings_json(js)) == 1


@pytest.mark.parametrize("kw, match", [({"out": "x.mp3"}, "must end in .wav")])
def test_bad_options(tmp_path, kw, match):
    with pytest.raises(TgtError, match=match):
        tts_command(cfg(tmp_path, **kw))
