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
    ap.add_argument("--threads", type=int, default=0, help="torch CPU threads (0: torch's default)")
    args = ap.parse_args()
    from library_build.generate_stage import load_generator

    work = Path(args.work)
    if args.threads:
        import torch

        torch.set_num_threads(args.threads)
    base = rss_mb()
    t0 = time.perf_counter()
    gen = load_generator(work / "libraries", work / "models" / "classifier", work / "models" / "word_selector",
                         methods=("ours", "random", "robot"))
    load_s = time.perf_counter() - t0
    shared = gen.shared_encoder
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
        times, split, cpu = [], [], []
        for i in range(args.repeats):
            t, c = time.perf_counter(), time.process_time()
            m = gen.generate(seed=i, **kwargs)
            times.append(1000 * (time.perf_counter() - t))
            cpu.append(1000 * (time.process_time() - c))
            split.append(m.timings_ms)
        rows.append((label, statistics.median(times), min(times), m.speech.duration, statistics.median(cpu)))
        parts[label] = {k: statistics.median(s.get(k, 0.0) for s in split)
                        for k in ("speech_ms", "text_models_ms", "retrieval_ms", "merge_ms")}
    tts = []
    for _ in range(args.repeats):
        t = time.perf_counter()
        gen.speak(TEXT)
        tts.append(1000 * (time.perf_counter() - t))
    print(f"models loaded in {load_s:.1f} s; utterance {speech.duration:.1f} s, {len(speech.words)} words")
    print(f"{'what':<26} {'median ms':>10} {'best ms':>8} {'CPU ms':>7} {'x real time':>12}")
    for label, med, best, dur, c in rows:
        print(f"{label:<26} {med:>10.0f} {best:>8.0f} {c:>7.0f} {med / 1000 / dur:>12.3f}")
    print("(CPU ms: process time of the call, all threads; on a busy machine the wall time is mostly waiting)")
    print(f"{'TTS alone':<24} {statistics.median(tts):>10.0f} {min(tts):>8.0f} "
          f"{statistics.median(tts) / 1000 / speech.duration:>12.3f}")
    print(f"\nwhere the time goes (median ms; text models: {'one shared encoder pass' if gen.shared_encoder else 'separate passes'})")
    print(f"{'what':<26} {'speech':>7} {'text models':>12} {'retrieval':>10} {'merge':>7}")
    for label, p in parts.items():
        print(f"{label:<26} {p['speech_ms']:>7.1f} {p['text_models_ms']:>12.1f} {p['retrieval_ms']:>10.1f} "
              f"{p['merge_ms']:>7.1f}")
    if shared is not None:  # the shared pass gives what the three separate calls give
        import numpy as np

        from library_build.generate import _raw_type_probs

        words = [w.text for w in speech.words]
        probs, scores, emb = shared.analyse(words)
        sep = (_raw_type_probs(gen.classifier, words), gen.word_selector.score_words(words),
               gen.libraries.imagistic.embed(words))
        diff = max(float(np.abs(a - b).max()) for a, b in zip((probs, scores, emb), sep))
        print(f"shared pass vs separate calls: max abs difference {diff:.2e}")
    print(f"peak RSS {rss_mb():.0f} MB (python + torch before loading: {base:.0f} MB)")


if __name__ == "__main__":
    main()
