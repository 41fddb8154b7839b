"""Build time of the three libraries at TED scale and query latency per library.

    .venv/bin/python benchmarks/bench_libraries.py [--scale 1.0] [--encoder minilm|tiny] [--keep DIR]

A corpus of the TED Gesture-Type release's size (6,534 beats, 3,083 no-gestures, about 4,000 imagistic
gestures; 34 concepts) is written with the library tests' factory (tests/library_build/library_factory.py), then
`build_libraries` runs on it with the real text encoder, stage by stage timed, and each library is queried a
few hundred times. Prints one table; --scale shrinks the corpus for a quick run.
"""

from __future__ import annotations

import argparse
import shutil
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests" / "library_build"))

import library_factory  # noqa: E402

from library_build import stage as stage_mod  # noqa: E402
from library_build.library import load_libraries  # noqa: E402
from library_build.no_gesture import end_labans  # noqa: E402

TED = {"Beat": 6534, "No-Gesture": 3083, "Imagistic": 4000}
PER_SEGMENT = 9


class Timer:
    """Wall time of named phases, taken by wrapping the stage's building blocks."""

    def __init__(self):
        self.times: dict[str, float] = {}

    def wrap(self, module, name, label):
        fn = getattr(module, name)

        def timed(*a, **k):
            t = time.perf_counter()
            try:
                return fn(*a, **k)
            finally:
                self.times[label] = self.times.get(label, 0.0) + time.perf_counter() - t

        setattr(module, name, timed)


def latency(fn, n):
    """(median, best) milliseconds per call: the machine is shared, so the median says what a caller sees
    and the best what the code costs."""
    times = []
    for i in range(n):
        t = time.perf_counter()
        fn(i)
        times.append(time.perf_counter() - t)
    return float(np.median(times) * 1e3), float(np.min(times) * 1e3)


def feature_sweep(corpora: list[str], k_range=(10, 60)) -> None:
    """Cluster coherence of each feature choice on corpora with known concepts (docs/decisions/
    imagistic-clusters.md): purity / ARI at the true number of concepts, at the silhouette's k, and the
    leave-one-out 1-nearest-neighbour concept accuracy (how separable the concepts are at all)."""
    from scipy.spatial.distance import cdist

    from library_build.clips import Limits, extract_clips, screen
    from library_build.clustering import agreement, cluster_gestures, cut
    from library_build.features import feature_matrix
    from tgt_dataset.corpus import read_corpus

    variants = [("wrists", "arclength", 0.7, "none"), ("wrists", "arclength", 0.0, "none"),
                ("wrists", "time", 0.7, "none"), ("wrists", "time", 0.0, "none"),
                ("wrists", "arclength", 0.7, "dominant"), ("bones", "arclength", 0.7, "none"),
                ("bones", "arclength", 0.0, "none"), ("bones", "time", 0.0, "none")]
    for path in corpora:
        corpus = read_corpus(path)
        clips, _ = screen(extract_clips(corpus, ("Imagistic",), progress=False)[0], Limits())
        truth = np.array([c.concept for c in clips])
        k_true = len(set(truth))
        print(f"\n{path}: {len(clips)} imagistic gestures of {k_true} concepts\n")
        print(f"| representation | points by | crop | mirror | 1-NN acc | purity@{k_true} | ARI@{k_true} | "
              f"k (silhouette) | purity@k | inv. purity@k | ARI@k | purity@34 |")
        print("|---|---|---|---|---|---|---|---|---|---|---|---|")
        for rep, par, crop, mirror in variants:
            x = feature_matrix([c.motion for c in clips], 16, mirror, par, rep, crop)
            d = cdist(x, x)
            np.fill_diagonal(d, np.inf)
            nn = float((truth[d.argmin(1)] == truth).mean())
            cl = cluster_gestures(x, None, k_range)
            at_true = agreement(cut(cl.tree, k_true), truth)
            at_k = agreement(cl.labels, truth)
            at_34 = agreement(cut(cl.tree, 34), truth)
            print(f"| {rep} | {par} | {crop:g} | {mirror} | {nn:.3f} | {at_true['purity']:.3f} | {at_true['ari']:.3f} "
                  f"| {cl.k} | {at_k['purity']:.3f} | {at_k['inverse_purity']:.3f} | {at_k['ari']:.3f} "
                  f"| {at_34['purity']:.3f} |")


def evaluate(libraries: str, corpus_path: str, seed: int = 0) -> None:
    """The checks of the issue on a corpus with known concepts that the libraries were not built from:
    imagistic retrieval accuracy (each imagistic gesture's representative word, in its sentence, retrieves a
    gesture of its concept), beat landing (every motion keyframe on its audio keyframe), and no-gesture end
    poses against the real neighbours' Labanotation."""
    from library_build.clips import extract_clips
    from tgt_dataset.corpus import read_corpus
    from tgt_dataset.motion.distance import laban_distance

    libs = load_libraries(libraries)
    corpus = read_corpus(corpus_path)
    rng = np.random.default_rng(seed)
    clips, _ = extract_clips(corpus, ("Imagistic", "Beat", "No-Gesture"), progress=False)
    img = [c for c in clips if c.type == "Imagistic" and c.word_positions and c.word_positions[0] >= 0]
    lib = libs.imagistic
    concept_of = lib.entries["concept"].to_numpy()
    word_concept = concept_of[lib.words["entry"].to_numpy()]
    hit_cluster = hit_word = hit_sample = 0
    cands = []
    for c in img:
        emb = lib.embed(c.sentence)[c.word_positions[0]]
        r = lib.query_embedding(emb, rng, sample="cluster")
        hit_cluster += concept_of[r.entry] == c.concept
        hit_word += word_concept[r.detail["word_row"]] == c.concept
        r = lib.query_embedding(emb, rng, sample="word")
        hit_sample += concept_of[r.entry] == c.concept
        cands.append(r.detail["candidates"])
    n = max(len(img), 1)
    print(f"\nimagistic retrieval on {corpus_path} ({len(img)} queries, library {libraries}):")
    print(f"  nearest representative word of the query's concept:                       {hit_word / n:.3f}")
    print(f"  gesture of the query's concept, sample=cluster (any member of its cluster): {hit_cluster / n:.3f}")
    print(f"  gesture of the query's concept, sample=word (default; median {np.median(cands):.0f} candidates): "
          f"{hit_sample / n:.3f}")
    # beats: the audio keyframes of a held-out beat are its own motion keyframes, its length the audio length
    from library_build.beat import beat_keyframes
    worst, exact, total = 0.0, 0, 0
    for c in (c for c in clips if c.type == "Beat"):
        akf = beat_keyframes(c.motion, c.fps, before=c.before, after=c.after)
        if akf.size == 0:
            continue
        r = libs.beat.query(akf, c.n_frames)
        src = r.detail["source_keyframes"]
        worst = max(worst, float(np.abs(r.motion[r.keyframes] - libs.beat.motion(r.entry)[src]).max()))
        exact += bool(r.detail["exact_count"])
        total += 1
    print(f"beat: {total} queries, same keyframe count found for {exact / max(total, 1):.3f}; largest gap between "
          f"a warped keyframe pose and its source pose {worst:.2e} m")
    truth = Path(corpus_path) / "truth" / "gestures.parquet"
    if truth.is_file():  # a synth folder: its beats' true hit times
        import pandas as pd
        hits = {r.id: np.asarray(r.hits, float) for r in pd.read_parquet(truth).itertuples() if r.type == "Beat"}
        errs, same, n_b = [], 0, 0
        for c in (c for c in clips if c.type == "Beat" and c.id in hits):
            kf = beat_keyframes(c.motion, c.fps, before=c.before, after=c.after)
            t_kf = c.start + kf / c.fps
            h = hits[c.id]
            same += kf.size == h.size
            n_b += 1
            if kf.size:
                errs += [float(np.min(np.abs(t_kf - x))) for x in h]
        e = np.array(errs) * 1000
        print(f"beat keyframes against the true stroke hits ({n_b} beats): same count {same / max(n_b, 1):.3f}; "
              f"hit to nearest keyframe median {np.median(e):.0f} ms, 90th percentile {np.percentile(e, 90):.0f} ms")
    # no-gestures between their real neighbours
    by_seg = {}
    for c in clips:
        by_seg.setdefault(c.segment, []).append(c)
    costs, exact_ends, q = [], 0, 0
    for seq in by_seg.values():
        seq.sort(key=lambda c: c.start)
        for i, c in enumerate(seq):
            if c.type != "No-Gesture" or i == 0 or i == len(seq) - 1:
                continue
            prev, nxt = end_labans(seq[i - 1].motion)[1], end_labans(seq[i + 1].motion)[0]
            r = libs.no_gesture.query(prev, nxt, c.n_frames)
            first, last = end_labans(r.motion)
            costs.append(laban_distance(prev[None], first[None]) + laban_distance(last[None], nxt[None]))
            exact_ends += bool(np.array_equal(first[[1, 3]], prev[[1, 3]]) and np.array_equal(last[[1, 3]], nxt[[1, 3]]))
            q += 1
    print(f"no-gesture: {q} queries between real neighbours; wrist Labanotation of both ends equal to the "
          f"neighbours' for {exact_ends / max(q, 1):.3f}; mean distance {np.mean(costs) if costs else float('nan'):.3f} "
          f"(0 = same states, 1 = opposite, per wrist and end)")


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--features", nargs="*", default=None,
                    help="compare feature choices on these corpora (with concepts) instead of timing the build")
    ap.add_argument("--evaluate", nargs=2, metavar=("LIBRARIES", "CORPUS"), default=None,
                    help="retrieval checks of built libraries on a held-out corpus with concepts")
    ap.add_argument("--scale", type=float, default=1.0)
    ap.add_argument("--encoder", default="minilm")
    ap.add_argument("--keep", default="")
    ap.add_argument("--queries", type=int, default=500)
    args = ap.parse_args()
    if args.features is not None:
        feature_sweep(args.features)
        return
    if args.evaluate:
        evaluate(*args.evaluate)
        return

    total = sum(TED.values())
    n_gestures = int(total * args.scale)
    segments = max(1, n_gestures // PER_SEGMENT)
    p = [TED["Imagistic"] / total, TED["Beat"] / total, TED["No-Gesture"] / total]
    work = Path(args.keep) if args.keep else Path(tempfile.mkdtemp(prefix="bench-lib-"))
    if work.exists() and args.keep:
        shutil.rmtree(work)
    work.mkdir(parents=True, exist_ok=True)
    rows = []
    t = time.perf_counter()
    data = library_factory.make_corpus_data(seed=0, segments=segments, per_segment=PER_SEGMENT, n_concepts=34,
                                            proportions=p)
    library_factory.write_test_corpus(work / "corpus", data)
    counts = {k: sum(g.type == k for g in data.gestures) for k in TED}
    frames = sum(next(iter(v.values())).n_frames for v in data.poses.values())
    rows.append(("corpus written (not part of the build)", time.perf_counter() - t, ""))

    timer = Timer()
    timer.wrap(stage_mod, "extract_clips", "cut gestures from the corpus")
    timer.wrap(stage_mod, "build_beat_library", "beat: keyframes + index")
    timer.wrap(stage_mod, "build_no_gesture_library", "no-gesture: keyframes + Labanotation")
    timer.wrap(stage_mod, "build_imagistic_library", "imagistic: features, Ward, silhouette, embeddings")
    import library_build.imagistic as img
    timer.wrap(img, "embed_words", "  of which: word embeddings")
    timer.wrap(img, "cluster_gestures", "  of which: clustering + choice of k")
    t = time.perf_counter()
    stats = stage_mod.build_libraries(work / "corpus", work / "libraries", encoder=args.encoder, progress=False)
    build = time.perf_counter() - t
    order = ["cut gestures from the corpus", "imagistic: features, Ward, silhouette, embeddings",
             "  of which: clustering + choice of k", "  of which: word embeddings", "beat: keyframes + index",
             "no-gesture: keyframes + Labanotation"]
    for label in order:
        rows.append((label, timer.times.get(label, float("nan")), ""))
    rows.append(("build-libraries total (incl. writing)", build, ""))

    libs = load_libraries(work / "libraries")
    rng = np.random.default_rng(0)
    lib_i = libs.imagistic
    emb = lib_i.embeddings[rng.integers(0, len(lib_i.words), args.queries)]
    q_img = latency(lambda i: lib_i.query_embedding(emb[i], rng), args.queries)
    sent = "and then we saw the enormous ball rise up over the wall".split()
    lib_i.query([5], sent, rng)  # load the encoder once
    q_txt = latency(lambda i: lib_i.query([5], sent, rng), max(20, args.queries // 10))
    q_beat_args = []
    for _ in range(args.queries):
        n = int(rng.integers(30, 120))
        k = int(rng.integers(1, 7))
        q_beat_args.append((np.sort(rng.choice(np.arange(1, n - 1), k, replace=False)), n))
    q_beat = latency(lambda i: libs.beat.query(*q_beat_args[i]), args.queries)
    ends = [end_labans(libs.beat.store[int(i)]) for i in rng.integers(0, len(libs.beat), args.queries)]
    q_ng = latency(lambda i: libs.no_gesture.query(ends[i][1], ends[i - 1][0], 40), args.queries)

    s = stats
    print(f"\nLibraries at {args.scale:g} x TED scale: {counts['Beat']} beats, {counts['No-Gesture']} no-gestures, "
          f"{counts['Imagistic']} imagistic ({frames} frames at 25 fps), encoder {args.encoder}, "
          f"2-core machine\n")
    print(f"| {'phase':52s} | {'seconds':>8s} |")
    print(f"|{'-' * 54}|{'-' * 10}|")
    for label, sec, _ in rows:
        print(f"| {label:52s} | {sec:8.2f} |")
    print()
    print(f"| {'query':56s} | {'median ms':>9s} | {'best ms':>8s} |")
    print(f"|{'-' * 58}|{'-' * 11}|{'-' * 10}|")
    for label, (med, best) in (("imagistic, from an embedding (cosine + sample)", q_img),
                               ("imagistic, a word in a 12-word sentence (with encoder)", q_txt),
                               ("beat (count + closest length + warp)", q_beat),
                               ("no-gesture (Labanotation distance + stretch to 40)", q_ng)):
        print(f"| {label:56s} | {med:9.3f} | {best:8.3f} |")
    a = s["imagistic"].get("agreement", {})
    print(f"\nimagistic: {s['imagistic']['entries']} in {s['imagistic']['clusters']} clusters "
          f"(silhouette {s['imagistic']['silhouette_chosen']:.3f}; at k=34: {s['imagistic']['silhouette_at_paper_k']}), "
          f"purity {a.get('purity', float('nan')):.3f}, ARI {a.get('ari', float('nan')):.3f}; "
          f"beat {s['beat']['entries']}, no-gesture {s['no_gesture']['entries']}")
    if not args.keep:
        shutil.rmtree(work, ignore_errors=True)


if __name__ == "__main__":
    main()
