"""`tgt tts`: text -> <out>.wav + <out>.json (per-word timings). Plain dict in, files out."""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from tgt_dataset.errors import ArtifactExistsError, TgtError
from tgt_dataset.params import Common, build_params

from .tts import get_tts, write_wav, write_word_timings_json


@dataclass(frozen=True, kw_only=True)
class TTSOptions(Common):
    """configs/tts.yaml."""

    text: str
    out: str = "speech.wav"
    voice: str = "en-us"
    rate_wpm: int = 135
    pitch: int = 50


def tts_command(cfg: dict) -> None:
    """Synthesise cfg["text"] and write the WAV at cfg["out"] and its word timings beside it (.json)."""
    o = build_params(TTSOptions, cfg, "tts")
    out = Path(o.out)
    if out.suffix.lower() != ".wav":
        raise TgtError(f"tts: out={out} must end in .wav")
    timings = out.with_suffix(".json")
    if not o.overwrite:
        for p in (out, timings):
            if p.exists():
                raise ArtifactExistsError(p)
    speech = get_tts("espeak", voice=o.voice, rate_wpm=o.rate_wpm, pitch=o.pitch).synthesize(o.text)
    # Timings first: a WAV on disk always has its JSON beside it.
    write_word_timings_json(timings, speech.words, speech.sample_rate, speech.duration)
    write_wav(out, speech)
    n = len(speech.words)
    print(f"wrote {out} ({speech.duration:.2f} s, {n} word{'s' if n != 1 else ''}) and {timings}")
