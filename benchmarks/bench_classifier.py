"""Benchmark: gesture-type classifier training time in frozen mode at TED scale, and prediction speed.

    python benchmarks/bench_classifier.py                 # a TED-scale text corpus (13,714 gestures), MiniLM
    python benchmarks/bench_classifier.py --corpus DIR    # any annotated corpus (e.g. a `tgt synth` output)
    python benchmarks/bench_classifier.py --gestures 2000 --encoder tiny   # quick look

The built-in corpus is text only (training needs words and gesture spans, not poses): clips of 3-6 gestures
with the paper's type proportions (Beat 48%, Imagistic 30%, No-Gesture 22%), 2-8 words per gesture at about
2.5 words per second. Its macro-F1 says little (its words are drawn from small lexicons); the times are the
point. Threads: torch's default (all cores the process may use); the table prints how many."""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

import numpy as np

IMAGE = ("ball circle tower road box river mountain wave door wall tree window bridge ladder hole line cup "
         "house bottle table").split()
SHAPE = "big small tall long round wide huge tiny high deep flat narrow".split()
EMPH = "really very never always important truly absolutely every most key crucial must".split()
FILL = "um uh so well then you know and like okay right".split()
FUNC = "the a it is was we they this that of to in on with for".split()
TYPES = ("Beat", "Imagistic", "No-Gesture")


def gesture_words(kind: str, rng) -> list[str]:
    if kind == "Imagistic":
        n = int(rng.integers(2, 6))
        body = [str(rng.choice(FUNC))] + [str(rng.choice(SHAPE)) for _ in range(n - 2)] + [str(rng.choice(IMAGE))]
        return body
    pool = EMPH if kind == "Beat" else FILL
    n = int(rng.integers(3, 9) if kind == "Beat" else rng.integers(2, 7))
    return [str(rng.choice(pool)) if rng.random() < 0.4 else str(rng.choice(FUNC)) for _ in range(n)]


def ted_scale_corpus(path: Path, n_gestures: int = 13714, seed: int = 0) -> Path:
    from tgt_dataset.artifacts import artifact_writer
    from tgt_dataset.corpus import CorpusData, write_corpus
    from tgt_dataset.records import GestureAnnotation, Segment, WordTiming

    rng = np.random.default_rng(seed)
    segs, gestures, made, v = [], [], 0, 0
    while made < n_gestures:
        t = 0.0
        for c in range(int(rng.integers(4, 9))):
            sid, words, start = f"bench{v:04d}_{c:02d}", [], t
            for k in range(int(rng.integers(3, 7))):
                if made >= n_gestures:
                    break
                kind = TYPES[int(rng.choice(3, p=[0.48, 0.30, 0.22]))]
                ws = gesture_words(kind, rng)
                g0 = t
                for w in ws:
                    words.append(WordTiming(w, t, t + 0.32))
                    t += 0.4
                gestures.append(GestureAnnotation(segment=sid, start=g0, end=t, type=kind, id=f"{sid}_{k}",
                                                  words=(ws[-1],) if kind == "Imagistic" else (),
                                                  source="ground_truth"))
                made += 1
            if words:
                segs.append(Segment(id=sid, video=f"bench{v:04d}", speaker=f"spk{v % 400}", start=start, end=t,
                                    words=tuple(words)))
            t += 2.0
        v += 1
    with artifact_writer(path, "bench_corpus") as w:
        write_corpus(w, CorpusData(segments=segs, gestures=gestures))
    return path


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--corpus", help="an annotated corpus (default: build the TED-scale text corpus)")
    ap.add_argument("--gestures", type=int, default=13714, help="gestures in the built-in corpus")
    ap.add_argument("--encoder", default=None, help="encoder spec (default: packaged MiniLM; 'tiny' for a smoke run)")
    ap.add_argument("--factor", type=int, default=6, help="augmentation factor")
    ap.add_argument("--epochs", type=int, default=15)
    ap.add_argument("--patience", type=int, default=4, help="early stopping (0: all epochs)")
    args = ap.parse_args()

    import torch

    from tgt_dataset.text.encoder import resolve_encoder
    from training.augment import Augmentation
    from training.loop import TrainSettings
    from training.train import (DataSettings, classifier_of, classifier_splits, classifier_test_metrics,
                                fit_classifier, load_examples)

    with tempfile.TemporaryDirectory() as tmp:
        t0 = time.perf_counter()
        corpus = Path(args.corpus) if args.corpus else ted_scale_corpus(Path(tmp) / "corpus", args.gestures)
        t_make = time.perf_counter() - t0
        from tgt_dataset.corpus import read_corpus

        n_gestures = len(read_corpus(corpus).gestures_df)
        data = DataSettings()
        examples = classifier_splits(load_examples(corpus, data), data)
        train = [e for e in examples if e.split == "train"]
        test = [e for e in examples if e.split == "test"]
        s = TrainSettings(epochs=args.epochs, patience=args.patience, progress=False)
        t0 = time.perf_counter()
        fitted, n_aug = fit_classifier(examples, args.encoder, s, Augmentation(factor=args.factor))
        t_fit = time.perf_counter() - t0
        result = fitted.result
        clf = classifier_of(fitted, s)
        m = classifier_test_metrics(clf, test)
        test_words = [list(e.words) for e in test]
        n_test_words = sum(len(w) for w in test_words)
        clf.word_probs(test_words[:8])  # warm-up
        t0 = time.perf_counter()
        clf.word_probs(test_words)
        t_pred = time.perf_counter() - t0
        sentence = "so we built a really huge round tower right next to the river".split()
        t0 = time.perf_counter()
        for _ in range(20):
            clf.predict_words(sentence)
        t_one = (time.perf_counter() - t0) / 20

    rows = [
        ("encoder", resolve_encoder(args.encoder).split("/")[-2] if args.encoder is None else args.encoder),
        ("torch threads", str(torch.get_num_threads())),
        ("corpus gestures / texts / words", f"{n_gestures:,} / {len(examples):,} / "
                                            f"{sum(len(e.words) for e in examples):,}"),
        ("train texts -> augmented", f"{len(train):,} -> {n_aug:,} (x{args.factor})"),
        ("augmented training words", f"{sum(len(e.words) for e in train) * args.factor:,} (about)"),
        ("corpus build (s)", f"{t_make:.1f}" if not args.corpus else "-"),
        ("frozen: encode + cache (s)", f"{result.seconds['encode']:.1f}"),
        (f"frozen: token head, {len(fitted.token_result.history)} of {args.epochs} epochs (s)",
         f"{result.seconds.get('token_head', 0):.1f}"),
        (f"frozen: word head, {len(result.history)} of {args.epochs} epochs, best {result.best_epoch} (s)",
         f"{result.seconds['train']:.1f}"),
        ("frozen: total fit (s)", f"{t_fit:.1f}"),
        ("test macro-F1 (window 5 / none)", f"{m['window']['macro_f1']:.3f} / {m['no_window']['macro_f1']:.3f}"),
        ("prediction, batched (words/s)", f"{n_test_words / t_pred:,.0f}  ({n_test_words:,} words)"),
        ("prediction, one 13-word sentence (ms)", f"{t_one * 1000:.1f}  ({len(sentence) / t_one:,.0f} words/s)"),
    ]
    w = max(len(k) for k, _ in rows)
    print(f"{'measure'.ljust(w)}  value")
    print("-" * (w + 40))
    for k, v in rows:
        print(f"{k.ljust(w)}  {v}")


if __name__ == "__main__":
    main()
