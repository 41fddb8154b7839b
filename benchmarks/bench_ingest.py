"""OpenPose JSON ingest throughput (frames per second), serial and over the process pool.

    python benchmarks/bench_ingest.py [--videos 4] [--frames 1500] [--people 2] [--workers 1 2] [--ray] [--parts]

Writes OpenPose 1.3 JSON like TED's (BODY_25 + 70 face + 2 x 21 hand points per person, three decimals,
about 8 KB per person-frame; Yoon's 106 h of raw TED poses are 80 GB for ~9.5 M frames, ~8.5 KB a frame)
into a temporary folder, then times `tgt ingest source=openpose` end to end (listing, parsing, speaker
tracking, QC filters, pose shards, tables, provenance hashes) and, separately, the JSON parsing alone.
Prints a table and what the TED release (9.5 M frames) would take at each measured rate; the last line reads
`openpose ingest: <n> frames/s end to end (<k> workers)` for the largest pool measured. `--ray` adds a run
with executor=ray on a local Ray instance (its start, a few seconds, is part of the wall time). Run it with
another checkout's package first on PYTHONPATH to measure a before/after pair with the same data.
`--parts` adds where the CPU of a workers=1 ingest goes, in microseconds a frame (see `parts`).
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


def thread_cpu(fn) -> float:
    """The CPU seconds of this thread that fn() takes."""
    t0 = time.thread_time()
    fn()
    return time.thread_time() - t0


def parts(root: Path, out: Path, n: int, repeat: int) -> list[tuple[str, float]]:
    """CPU seconds a frame of the parts of `tgt ingest source=openpose`, workers=1 (the run is in this thread).

    The per-video functions are timed inside the run (wrapped: a few calls a video, no measurable overhead);
    of `repeat` runs the one with the least CPU is shown, all its parts from that run. The per-frame steps of
    the reader are timed apart, since wrapping 3 calls a frame would add its own cost: the reader's loop over
    every file is run with its first step only (open relative to the folder + fstat + read + close), then
    with sha256 added, then with orjson.loads added (each the best of `repeat`); each step is the difference."""
    import hashlib

    import orjson

    from tgt_dataset.ingest import openpose_fast, process, stage
    from tgt_dataset.ingest.common import IngestParams

    timed = {(openpose_fast, "read_fast"): "read_openpose_folder (fast reader)",
             (openpose_fast, "_frame_names"): "listing the folder",
             (openpose_fast, "_parse"): "reading and parsing the frames (_parse)",
             (openpose_fast, "_coordinates"): "coordinate detection", (openpose_fast, "detect_layout"): "layout",
             (openpose_fast, "track_speaker_video"): "speaker tracking",
             (process, "process_clip"): "QC filters (process_clip)", (process, "write_shard"): "pose shards (zlib)",
             (stage, "_write"): "tables, report", (stage, "folder_sha256"): "input digest (driver)"}
    originals = {key: getattr(*key) for key in timed}
    spent: dict[str, float] = {}

    def wrapped(fn, label):
        def call(*a, **k):
            t0 = time.thread_time()
            try:
                return fn(*a, **k)
            finally:
                spent[label] += time.thread_time() - t0
        return call

    runs = []
    try:
        for key, label in timed.items():
            setattr(*key, wrapped(originals[key], label))
        for _ in range(repeat):
            spent = dict.fromkeys(timed.values(), 0.0)
            total = thread_cpu(lambda: stage.ingest("openpose", root, out, IngestParams("openpose"), workers=1,
                                                    overwrite=True))
            runs.append((total, spent))
    finally:
        for key, fn in originals.items():
            setattr(*key, fn)
    total, best = min(runs, key=lambda r: r[0])
    folders = [(v, sorted(os.listdir(v))) for v in sorted(root.iterdir())]

    def reader_loop(steps: int):
        sha256, loads = hashlib.sha256, orjson.loads
        for v, names in folders:
            dfd = os.open(v, os.O_RDONLY)
            try:
                for name in names:
                    fd = os.open(name, os.O_RDONLY, dir_fd=dfd)
                    data = os.read(fd, os.fstat(fd).st_size)
                    os.close(fd)
                    if steps > 1:
                        sha256(data).hexdigest()
                    if steps > 2:
                        loads(data)
            finally:
                os.close(dfd)

    upto = [min(thread_cpu(lambda: reader_loop(k)) for _ in range(repeat)) for k in (1, 2, 3)]
    steps = {"open + fstat + read + close": upto[0], "sha256 of the bytes": upto[1] - upto[0],
             "orjson.loads": upto[2] - upto[1]}
    reader, parse = best["read_openpose_folder (fast reader)"], best["reading and parsing the frames (_parse)"]
    rows = [("tgt ingest, workers=1 (all of it)", total), ("read_openpose_folder (fast reader)", reader),
            ("  reading and parsing the frames (_parse)", parse)]
    rows += [(f"    {label}", c) for label, c in steps.items()]
    rows.append(("    the rest of _parse (per-person Python, values to float64)", parse - upto[2]))
    inside = ["listing the folder", "coordinate detection", "layout", "speaker tracking"]
    rows += [(f"  {label}", best[label]) for label in inside]
    rows.append(("  the rest of the reader (the speaker's arrays)", reader - parse - sum(best[k] for k in inside)))
    after = ["QC filters (process_clip)", "pose shards (zlib)", "tables, report", "input digest (driver)"]
    rows += [(label, best[label]) for label in after]
    rows.append(("the rest (clips, words, _stage.json, ...)", total - reader - sum(best[k] for k in after)))
    return [(label, c / n) for label, c in rows]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--videos", type=int, default=4)
    ap.add_argument("--frames", type=int, default=1500, help="frames per video")
    ap.add_argument("--people", type=int, default=2, help="people per frame (speaker + others)")
    ap.add_argument("--workers", type=int, nargs="+", default=[1, 2])
    ap.add_argument("--repeat", type=int, default=3, help="runs of each; the fastest is reported (shared machines)")
    ap.add_argument("--ray", action="store_true", help="also time executor=ray (a local Ray instance)")
    ap.add_argument("--parts", action="store_true", help="also print the CPU a frame of each part of a workers=1 "
                    "ingest (listing, read, sha256, orjson, tracking, shards, ...)")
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
        if args.parts:
            print("| part (workers=1, this thread's CPU) | us a frame |\n|---|---|")
            for label, c in parts(root, tmp / "corpus_parts", n, args.repeat):
                print(f"| {label} | {c * 1e6:.1f} |")
            tiny = tmp / "tiny"  # what a run costs besides its frames: the pool's start, the tables, _stage.json
            for k in range(args.videos):
                write_video(tiny / f"v{k}", 10, args.people, rng)
            for w in args.workers:
                dt, cpu = timed(lambda w=w: ingest("openpose", tiny, tmp / "corpus_tiny", workers=w, overwrite=True,
                                                   # 10 frames of noise may not show the layout
                                                   params=IngestParams("openpose", keypoints="body25")))
                print(f"fixed cost of a run, workers={w}: {dt:.3f} s wall, {cpu:.3f} s CPU "
                      f"(`tgt ingest` of {args.videos} videos x 10 frames)")
        best = max((r for r in rows if r[0].startswith("tgt ingest") and "ray" not in r[0]), key=lambda r: r[1])
        print(f"openpose ingest: {n / best[2]:.0f} frames/s end to end ({best[1]} workers)")
    finally:
        shutil.rmtree(tmp, ignore_errors=True)


if __name__ == "__main__":
    main()
