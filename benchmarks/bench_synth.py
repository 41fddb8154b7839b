"""Benchmark: how many minutes of synthetic talk `tgt synth` makes per second of wall time.

    python benchmarks/bench_synth.py                      # 6 talks, 1 and 2 workers
    python benchmarks/bench_synth.py --talks 12 --workers 2
    python benchmarks/bench_synth.py --stages             # also time the parts of one talk (inline)

Each run writes a full output (OpenPose JSON per frame, WAV, pickles, MTurk CSV, corpus artifact) into a
temporary folder and reports talk minutes / wall second. Per-talk work runs in a spawn process pool of
`workers` processes; the crowd, pickles and tables are written by the main process afterwards. At the default
6 clips per talk a talk is about a minute; TED scale is 1,766 talks (about 20 clips each)."""

from __future__ import annotations

import argparse
import os
import tempfile
import time
from pathlib import Path


def _size(root: Path) -> tuple[int, int]:
    files = [p for p in root.rglob("*") if p.is_file()]
    return len(files), sum(p.stat().st_size for p in files)


def run(talks: int, workers: int, clips: int, seed: int) -> dict:
    from tgt_dataset.synth import make_synth_corpus

    with tempfile.TemporaryDirectory() as d:
        out = Path(d) / "synth"
        t0 = time.perf_counter()
        counts = make_synth_corpus(out, talks=talks, seed=seed, workers=workers, clips_per_talk=clips,
                                   progress=False, talks_per_worker=1)
        wall = time.perf_counter() - t0
        n_files, n_bytes = _size(out)
    minutes = counts["video_frames"] / 25.0 / 60.0
    return {"talks": talks, "workers": workers, "talk_min": minutes, "wall_s": wall, "min_per_s": minutes / wall,
            "frames_per_s": counts["video_frames"] / wall, "files": n_files, "mb": n_bytes / 1e6,
            "gestures": counts["gestures"]}


def stages(seed: int, clips: int) -> list[tuple[str, float]]:
    """Seconds per part for one talk, inline (the first talk pays for imports and the TTS helper start)."""
    from tgt_dataset.synth.config import make_config
    from tgt_dataset.synth.talk import generate_talk
    from tgt_dataset.synth.writers import write_talk

    cfg = make_config(talks=2, seed=seed, clips_per_talk=clips)
    generate_talk(0, cfg)  # warm up
    t0 = time.perf_counter()
    talk = generate_talk(1, cfg)
    t1 = time.perf_counter()
    with tempfile.TemporaryDirectory() as d:
        write_talk(talk, Path(d), Path(d) / "corpus")
        t2 = time.perf_counter()
    minutes = talk.n_frames / 25.0 / 60.0
    return [("generate (text, TTS, keyframes, plan, motion, camera, detector)", t1 - t0),
            ("write (OpenPose JSON, WAV, npz, corpus shards)", t2 - t1), ("talk minutes", minutes)]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--talks", type=int, default=6)
    ap.add_argument("--workers", type=int, nargs="+", default=[1, 2])
    ap.add_argument("--clips", type=int, default=6, help="clips per talk")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--stages", action="store_true", help="also time generation and writing of one talk")
    a = ap.parse_args()
    print(f"tgt synth benchmark: {a.talks} talks x {a.clips} clips, {os.cpu_count()} CPUs visible, "
          f"load average {os.getloadavg()[0]:.1f}")
    rows = [run(a.talks, w, a.clips, a.seed) for w in a.workers]
    head = (f"{'workers':>7} {'talks':>5} {'talk min':>8} {'wall s':>7} {'min/s':>6} {'frames/s':>8} {'files':>6} "
            f"{'MB':>6}")
    print(head)
    print("-" * len(head))
    for r in rows:
        print(f"{r['workers']:>7} {r['talks']:>5} {r['talk_min']:>8.2f} {r['wall_s']:>7.1f} {r['min_per_s']:>6.3f} "
              f"{r['frames_per_s']:>8.0f} {r['files']:>6} {r['mb']:>6.1f}")
    best = max(rows, key=lambda r: r["min_per_s"])
    ted_min = 106.1 * 60
    print(f"\nat {best['min_per_s']:.3f} talk min/s ({best['workers']} workers), TED scale (106.1 h) would take "
          f"about {ted_min / best['min_per_s'] / 3600:.1f} h and "
          f"{best['mb'] / best['talk_min'] * ted_min / 1e3:.0f} GB")
    if a.stages:
        print("\none talk, inline:")
        for name, v in stages(a.seed, a.clips):
            print(f"  {name:<66} {v:7.2f}{'' if name == 'talk minutes' else ' s'}")


if __name__ == "__main__":
    main()
