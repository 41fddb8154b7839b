"""Per-video costs and peak memory of the per-video stages on a synthetic corpus (docs/scaling.md).

    python benchmarks/bench_scale.py [--talks 200] [--workers 2] [--executor local] [--work DIR]

Runs, each as its own `tgt` process: `synth` (the corpus), `ingest source=synth`, `lift` (a lifter of the
default architecture, trained for a few steps on a separate small synthetic corpus: its numbers are not the
point, its cost per frame is), and reports what lift wrote (an overlay: the new stream only, nothing of its
input copied), and for ingest and lift: wall and CPU seconds (the process and the pool
workers it waited for), CPU-s per video and per 1,000 frames, bytes written per video, and peak RSS: of the
largest single process (the driver or one worker; `getrusage` of the children) and of the whole process tree
(the sum, sampled every 0.1 s). Run it at two corpus sizes: a peak that does not grow with the corpus is
memory bounded by one video. The machine's load is printed (shared machines: read the CPU seconds).
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import psutil

REPO = Path(__file__).resolve().parents[1]


def _tree_rss(pid: int) -> int:
    try:
        p = psutil.Process(pid)
        procs = [p] + p.children(recursive=True)
    except psutil.NoSuchProcess:
        return 0
    total = 0
    for q in procs:
        try:
            total += q.memory_info().rss
        except psutil.NoSuchProcess:
            pass
    return total


def run(args: list[str], cwd: Path) -> dict:
    """One tgt command: wall s, CPU s of it and its waited-for children, peak RSS (largest process, tree)."""
    t0 = time.perf_counter()
    with tempfile.TemporaryFile("w+") as out, tempfile.TemporaryFile("w+") as err:
        proc = subprocess.Popen([sys.executable, "-m", "tgt_dataset.cli", *args], cwd=cwd, stdout=out, stderr=err,
                                env={**os.environ, "PYTHONPATH": str(REPO)})
        peak = 0
        while True:
            pid, status, usage = os.wait4(proc.pid, os.WNOHANG)
            if pid:
                break
            peak = max(peak, _tree_rss(proc.pid))
            time.sleep(0.1)
        proc.returncode = os.waitstatus_to_exitcode(status)
        wall = time.perf_counter() - t0
        out.seek(0)
        err.seek(0)
        text, errors = out.read(), err.read()
    if proc.returncode != 0:
        raise SystemExit(f"tgt {' '.join(args)} failed:\n{errors[-3000:]}")
    # wait4's rusage: this command and every descendant it waited for (its pool workers); ru_maxrss is the
    # largest RSS any one of them reached (KiB on Linux)
    return {"wall_s": wall, "cpu_s": usage.ru_utime + usage.ru_stime, "max_process_rss_mib": usage.ru_maxrss / 1024,
            "tree_rss_mib": peak / 2 ** 20, "last_line": text.strip().splitlines()[-1] if text.strip() else ""}


def du(path: Path) -> int:
    return sum(f.stat().st_size for f in Path(path).rglob("*") if f.is_file())


def overlay_line(corpus: Path, lifted: Path) -> str:
    """What lift wrote, split by kind, and whether its shards hold the new stream alone (it is an overlay that
    reads everything else from its input through parent.json)."""
    import zipfile

    shards = sorted((lifted / "poses").glob("*.npz"))
    other_streams = sum(1 for f in shards for n in zipfile.ZipFile(f).namelist() if not n.startswith("3d__"))
    new, kinect = du(lifted / "poses"), du(lifted / "kinect") if (lifted / "kinect").is_dir() else 0
    rest = du(lifted) - new - kinect
    tables = sum(f.stat().st_size for f in corpus.glob("*.parquet"))
    return (f"lift wrote {new / 2 ** 20:.1f} MiB of shards holding the lifted 3d stream only ({len(shards)} shards, "
            f"{other_streams} arrays of any other stream), {kinect / 2 ** 20:.1f} MiB of Kinect CSVs and "
            f"{rest / 2 ** 10:.0f} KiB of report and records; the input's {du(corpus / 'poses') / 2 ** 20:.1f} MiB "
            f"of poses and {tables / 2 ** 10:.0f} KiB of tables are read through parent.json, not copied")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--talks", type=int, default=200)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--executor", default="local", choices=("local", "ray"))
    ap.add_argument("--work", default=None, help="keep the workspace here (default: a temporary folder)")
    a = ap.parse_args()
    work = Path(a.work) if a.work else Path(tempfile.mkdtemp(prefix="bench-scale-"))
    work.mkdir(parents=True, exist_ok=True)
    common = [f"work={work}", f"workers={a.workers}", "overwrite=true", "log_level=WARNING"]
    ex = [f"executor={a.executor}"]
    try:
        rows = {}
        rows["synth"] = run(["synth", f"talks={a.talks}", f"out={work}/synth", *common], work)
        rows["ingest"] = run(["ingest", "source=synth", f"input={work}/synth", f"out={work}/corpus", *common, *ex],
                             work)
        run(["synth", "talks=6", f"out={work}/lifter_synth", "seed=2000", *common], work)
        run(["train lifter", f"data=[{work}/lifter_synth/corpus]", f"out={work}/lifter", "max_epochs=1",
             "steps_per_epoch=20", "val_poses=300", "stat_poses=2000", "threads=1", *common], work)
        rows["lift"] = run(["lift", f"corpus={work}/corpus", f"lifter={work}/lifter", f"out={work}/corpus3d",
                            f"truth={work}/synth/corpus", *common, *ex], work)
        stage = json.loads((work / "corpus" / "_stage.json").read_text())
        frames, segments = stage["counts"]["frames"], stage["counts"]["segments"]
        videos = len([p for p in (work / "synth" / "openpose").iterdir() if p.is_dir()])
        json_bytes = du(work / "synth" / "openpose")
        written = {"ingest": du(work / "corpus"), "lift": du(work / "corpus3d")}
        load = os.getloadavg()
        print(f"synthetic corpus: {a.talks} talks, {videos} videos, {segments} segments, {frames:,} frames "
              f"({frames / videos:.0f} a video), OpenPose JSON {json_bytes / 2 ** 20:.0f} MiB; workers={a.workers}, "
              f"executor={a.executor}, {os.cpu_count()} CPUs, load {load[0]:.1f} / {load[1]:.1f} / {load[2]:.1f}")
        print(f"| {'stage':<7} | {'wall s':>7} | {'CPU s':>7} | {'CPU-s/video':>11} | {'CPU-s/1k frames':>15} | "
              f"{'MiB written/video':>17} | {'peak RSS, one process':>21} | {'peak RSS, tree':>14} |")
        print("|" + "|".join("-" * (k + 2) for k in (7, 7, 7, 11, 15, 17, 21, 14)) + "|")
        for name in ("ingest", "lift"):
            r = rows[name]
            print(f"| {name:<7} | {r['wall_s']:7.1f} | {r['cpu_s']:7.1f} | {r['cpu_s'] / videos:11.3f} | "
                  f"{1000 * r['cpu_s'] / frames:15.3f} | {written[name] / videos / 2 ** 20:17.3f} | "
                  f"{r['max_process_rss_mib']:17.0f} MiB | {r['tree_rss_mib']:10.0f} MiB |")
        print(overlay_line(work / "corpus", work / "corpus3d"))
        print(f"synth: {rows['synth']['wall_s']:.1f} s wall, {rows['synth']['cpu_s']:.1f} CPU s. "
              f"ingest: {rows['ingest']['last_line']}. lift: {rows['lift']['last_line'][:90]}")
    finally:
        if not a.work:
            shutil.rmtree(work, ignore_errors=True)


if __name__ == "__main__":
    main()
