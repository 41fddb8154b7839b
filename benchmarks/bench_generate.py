"""Generator latency for a ~10-second utterance after the models are loaded, with and without the TTS, and
memory. Needs a workspace made by `tgt demo` (default ./tgt-work).

    .venv/bin/python benchmarks/bench_generate.py --work tgt-work
"""

from __future__ import annotations

import argparse
import resource
import statistics
import time
from pathlib import Path

TEXT = ("So when we look at the big picture of how cities grow, we see that the roads spread out "
        "in a huge circle, and the people push forward together to build something that lasts")


def rss_mb() -> float:
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--work", default="tgt-work")
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--no-share", action="store_true", help="run the text models separately (the old path)")
    args = ap.parse_args()
    from library_build.generate_stage import load_generator

    work = Path(args.work)
    base = rss_mb()
    t0 = time.perf_counter()
    gen = load_generator(work / "libraries", work / "models" / "classifier", work / "models" / "word_selector",
                         methods=("ours", "random", "robot"))
    load_s = time.perf_counter() - t0
    if args.no_share:
        gen.shared_encoder = None
    speech = gen.speak(TEXT)
    gen.generate(method="ours", speech=speech)  # warm-up (first encoder call)
    from library_build.generate import GeneratorConfig

    paper = GeneratorConfig.preset_config("paper")
    rows, parts = [], {}
    for label, kwargs in (("ours, with TTS", {"text": TEXT}), ("ours, speech given", {"speech": speech}),
                          ("ours paper, speech given", {"speech": speech, "config": paper}),
                          ("random, speech given", {"speech": speech, "method": "random"}),
                          ("robot, speech given", {"speech": speech, "method": "robot"})):
        times, split = [], []
        for i in range(args.repeats):
            t = time.perf_counter()
            m = gen.generate(seed=i, **kwargs)
            times.append(1000 * (time.perf_counter() - t))
            split.append(m.timings_ms)
        rows.append((label, statistics.median(times), min(times), m.speech.duration))
        parts[label] = {k: statistics.median(s.get(k, 0.0) for s in split)
                        for k in ("speech_ms", "text_models_ms", "retrieval_ms", "merge_ms")}
    tts = []
    for _ in range(args.repeats):
        t = time.perf_counter()
        gen.speak(TEXT)
        tts.append(1000 * (time.perf_counter() - t))
    print(f"models loaded in {load_s:.1f} s; utterance {speech.duration:.1f} s, {len(speech.words)} words")
    print(f"{'what':<24} {'median ms':>10} {'best ms':>8} {'x real time':>12}")
    for label, med, best, dur in rows:
        print(f"{label:<24} {med:>10.0f} {best:>8.0f} {med / 1000 / dur:>12.3f}")
    print(f"{'TTS alone':<24} {statistics.median(tts):>10.0f} {min(tts):>8.0f} "
          f"{statistics.median(tts) / 1000 / speech.duration:>12.3f}")
    print(f"\nwhere the time goes (median ms; text models: {'one shared encoder pass' if gen.shared_encoder else 'separate passes'})")
    print(f"{'what':<26} {'speech':>7} {'text models':>12} {'retrieval':>10} {'merge':>7}")
    for label, p in parts.items():
        print(f"{label:<26} {p['speech_ms']:>7.1f} {p['text_models_ms']:>12.1f} {p['retrieval_ms']:>10.1f} "
              f"{p['merge_ms']:>7.1f}")
    print(f"peak RSS {rss_mb():.0f} MB (python + torch before loading: {base:.0f} MB)")


if __name__ == "__main__":
    main()
