"""OpenPose JSON ingest throughput (frames per second), serial and over the process pool.

    python benchmarks/bench_ingest.py [--videos 4] [--frames 1500] [--people 2] [--workers 1 2] [--ray]

Writes OpenPose 1.3 JSON like TED's (BODY_25 + 70 face + 2 x 21 hand points per person, three decimals,
about 8 KB per person-frame; Yoon's 106 h of raw TED poses are 80 GB for ~9.5 M frames, ~8.5 KB a frame)
into a temporary folder, then times `tgt ingest source=openpose` end to end (listing, parsing, speaker
tracking, QC filters, pose shards, tables, provenance hashes) and, separately, the JSON parsing alone.
Prints a table and what the TED release (9.5 M frames) would take at each measured rate; the last line reads
`openpose ingest: <n> frames/s end to end (<k> workers)` for the largest pool measured. `--ray` adds a run
with executor=ray on a local Ray instance (its start, a few seconds, is part of the wall time). Run it with
another checkout's package first on PYTHONPATH to measure a before/after pair with the same data.
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import shutil
import tempfile
import time
from pathlib import Path

import numpy as np

TED_FRAMES = 9_500_000


def cpu_seconds() -> float:
    """User + system CPU time of this process and its finished children (the pool's workers)."""
    own, kids = resource.getrusage(resource.RUSAGE_SELF), resource.getrusage(resource.RUSAGE_CHILDREN)
    return own.ru_utime + own.ru_stime + kids.ru_utime + kids.ru_stime


def write_video(folder: Path, frames: int, people: int, rng) -> int:
    folder.mkdir(parents=True)
    size = 0
    centers = [(640.0, 360.0)] + [(200.0 + 300 * k, 650.0) for k in range(people - 1)]
    for t in range(frames):
        ps = []
        for k, (cx, cy) in enumerate(centers):
            def pts(n, spread):
                sway = 20 * np.sin(t / 10)
                xy = np.column_stack([cx + rng.normal(0, spread, n) + sway, cy + rng.normal(0, spread, n)])
                c = rng.uniform(0.3, 0.95, n)
                return [round(float(v), 3) for v in np.column_stack([xy, c]).ravel()]
            ps.append({"person_id": [-1], "pose_keypoints_2d": pts(25, 120), "face_keypoints_2d": pts(70, 30),
                       "hand_left_keypoints_2d": pts(21, 20), "hand_right_keypoints_2d": pts(21, 20),
                       "pose_keypoints_3d": [], "face_keypoints_3d": [], "hand_left_keypoints_3d": [],
                       "hand_right_keypoints_3d": []})
        text = json.dumps({"version": 1.3, "people": ps})
        (folder / f"{folder.name}_{t:012d}_keypoints.json").write_text(text)
        size += len(text)
    return size


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--videos", type=int, default=4)
    ap.add_argument("--frames", type=int, default=1500, help="frames per video")
    ap.add_argument("--people", type=int, default=2, help="people per frame (speaker + others)")
    ap.add_argument("--workers", type=int, nargs="+", default=[1, 2])
    ap.add_argument("--repeat", type=int, default=3, help="runs of each; the fastest is reported (shared machines)")
    ap.add_argument("--ray", action="store_true", help="also time executor=ray (a local Ray instance)")
    args = ap.parse_args()

    import tgt_dataset
    from tgt_dataset.ingest.common import IngestParams
    from tgt_dataset.ingest.openpose import list_frame_files, read_frame_file, read_openpose_folder
    from tgt_dataset.ingest.stage import ingest

    print(f"tgt_dataset from {Path(tgt_dataset.__file__).parent}")

    tmp = Path(tempfile.mkdtemp(prefix="bench-ingest-"))
    try:
        rng = np.random.default_rng(0)
        root = tmp / "openpose"
        nbytes = sum(write_video(root / f"v{k}", args.frames, args.people, rng) for k in range(args.videos))
        n = args.videos * args.frames
        rows = []

        def parse_all():
            for v in sorted(root.iterdir()):
                for f, p in list_frame_files(v):
                    read_frame_file(p, f)

        def timed(fn):
            best = None
            for _ in range(args.repeat):
                t0, c0 = time.perf_counter(), cpu_seconds()
                fn()
                run = (time.perf_counter() - t0, cpu_seconds() - c0)
                best = run if best is None or run[0] < best[0] else best
            return best

        def read_all():
            for v in sorted(root.iterdir()):
                read_openpose_folder(v)

        rows.append(("stdlib JSON parse, 1 process", 1, *timed(parse_all)))
        rows.append(("read_openpose_folder, 1 proc", 1, *timed(read_all)))
        runs = [(w, "local") for w in args.workers] + ([(max(args.workers), "ray")] if args.ray else [])
        for w, executor in runs:
            def run(w=w, executor=executor):
                out = tmp / f"corpus{w}{executor}"
                kw = {"executor": executor} if executor != "local" else {}
                s = ingest("openpose", root, out, IngestParams("openpose"), workers=w, overwrite=True, **kw)
                assert s.frames == n, s
            name = f"tgt ingest, workers={w}" + (", ray" if executor == "ray" else "")
            rows.append((name, w, *timed(run)))
        load = os.getloadavg()[0]
        print(f"OpenPose JSON ingest: {args.videos} videos x {args.frames} frames, {args.people} people/frame "
              f"(body+face+hands), {nbytes / n / 1024:.1f} KB/frame, {os.cpu_count()} CPUs, load {load:.1f}")
        print(f"| {'run':<28} | {'wall s':>7} | {'frames/s':>8} | {'TED, wall':>9} | {'CPU s':>6} | "
              f"{'frames/CPU-s':>12} | {'TED at CPU cost':>19} |")
        print("|" + "|".join("-" * (k + 2) for k in (28, 7, 8, 9, 6, 12, 19)) + "|")
        for name, w, dt, cpu in rows:
            per_cpu = n / cpu
            free = TED_FRAMES / (per_cpu * min(w, 2)) / 3600  # the CPU work spread over min(workers, 2) cores
            print(f"| {name:<28} | {dt:7.2f} | {n / dt:8.0f} | {TED_FRAMES * dt / n / 3600:7.1f} h | {cpu:6.2f} | "
                  f"{per_cpu:12.0f} | {free:17.1f} h |")
        print(f"fastest of {args.repeat} runs. TED, wall: 9.5 M frames at the measured wall-clock rate (this machine, "
              "this load). TED at CPU cost: the measured CPU seconds per frame spread over min(workers, 2) cores "
              "with nothing else running. Ray's CPU s count only this process (its workers are not children).")
        own, kids = (resource.getrusage(k).ru_maxrss / 1024 for k in (resource.RUSAGE_SELF, resource.RUSAGE_CHILDREN))
        print(f"peak RSS: {own:.0f} MiB this process (the driver, and every video of the workers=1 runs), "
              f"{kids:.0f} MiB the largest pool worker; {nbytes / args.videos / 2 ** 20:.1f} MiB of JSON a video")
        best = max((r for r in rows if r[0].startswith("tgt ingest") and "ray" not in r[0]), key=lambda r: r[1])
        print(f"openpose ingest: {n / best[2]:.0f} frames/s end to end ({best[1]} workers)")
    finally:
        shutil.rmtree(tmp, ignore_errors=True)


if __name__ == "__main__":
    main()
