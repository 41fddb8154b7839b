"""`tgt tts`: text -> <out>.wav + <out>.json (per-word timings). Plain dict in, files out."""
from __future__ import annotations

from pathlib import Path

from tgt_dataset.errors import ArtifactExistsError, TgtError

from .tts import get_tts, write_wav, write_word_timings_json

TTS_KEYS = {"text", "out", "voice", "rate_wpm", "pitch"}


def tts_command(cfg: dict) -> None:
    """Synthesise cfg["text"] and write the WAV at cfg["out"] and its word timings beside it (.json)."""
    # Unknown keys are refused by hydra's struct config at the CLI; here only the needed ones are checked.
    missing = TTS_KEYS - set(cfg)
    if missing:
        raise TgtError(f"tts: missing option(s) {', '.join(sorted(missing))}")
    text = str(cfg["text"])
    out = Path(cfg["out"])
    if out.suffix.lower() != ".wav":
        raise TgtError(f"tts: out={out} must end in .wav")
    timings = out.with_suffix(".json")
    if not cfg.get("overwrite", False):
        for p in (out, timings):
            if p.exists():
                raise ArtifactExistsError(p)
    speech = get_tts("espeak", voice=str(cfg["voice"]), rate_wpm=int(cfg["rate_wpm"]),
                     pitch=int(cfg["pitch"])).synthesize(text)
    # Timings first: a WAV on disk always has its JSON beside it.
    write_word_timings_json(timings, speech.words, speech.sample_rate, speech.duration)
    write_wav(out, speech)
    n = len(speech.words)
    print(f"wrote {out} ({speech.duration:.2f} s, {n} word{'s' if n != 1 else ''}) and {timings}")
