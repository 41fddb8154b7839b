"""TTS real-time factor and audio-keyframe extraction speed.

    python benchmarks/bench_tts.py [--repeats 5]

RTF = synthesis wall time / audio duration (lower is faster; 0.01 = 100x faster than real time).
"""
from __future__ import annotations

import argparse
import statistics
import time

from tgt_dataset.speech import espeak
from tgt_dataset.speech.keyframes import audio_keyframes
from tgt_dataset.speech.tts import EspeakTTS

BASE = ("so when we think about the way people move their hands while they talk we often forget that "
        "every gesture carries a little piece of meaning and a little piece of rhythm, which is exactly "
        "what this toolkit tries to capture from thousands of recorded talks").split()


def sentence(n: int) -> str:
    return " ".join((BASE * (n // len(BASE) + 1))[:n]) + "."


def timed(fn, repeats: int):
    times, out = [], None
    for _ in range(repeats):
        t0 = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - t0)
    return statistics.median(times), out


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--repeats", type=int, default=5)
    args = ap.parse_args()
    t0 = time.perf_counter()
    if not espeak.available():
        raise SystemExit("libespeak-ng is not available")
    print(f"espeak helper start-up: {1000 * (time.perf_counter() - t0):.0f} ms (once per process)\n")
    tts = EspeakTTS()
    tts.synthesize("warm up")
    warm = tts.synthesize(sentence(10))
    audio_keyframes(warm.audio, warm.sample_rate)  # imports scipy/parselmouth once
    print(f"{'words':>6} {'audio s':>8} {'synth ms':>9} {'RTF':>7} {'keyframes ms':>13} {'kf ms per audio s':>18}")
    for n in (5, 15, 40, 100, 300):
        t_syn, sp = timed(lambda: tts.synthesize(sentence(n)), args.repeats)
        t_kf, (kf, _) = timed(lambda: audio_keyframes(sp.audio, sp.sample_rate), args.repeats)
        print(f"{n:>6} {sp.duration:>8.2f} {1000 * t_syn:>9.1f} {t_syn / sp.duration:>7.4f} "
              f"{1000 * t_kf:>13.2f} {1000 * t_kf / sp.duration:>18.2f}")
    print(f"\nmedian of {args.repeats} runs; voice {tts.voice}, {tts.rate_wpm} wpm")


if __name__ == "__main__":
    main()
