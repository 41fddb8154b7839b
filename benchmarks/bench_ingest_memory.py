"""Peak memory of `tgt ingest source=openpose` against the number of input frame files (docs/scaling.md).

    python benchmarks/bench_ingest_memory.py [--talks 4 40] [--workers 2] [--work DIR]

For each size, `tgt synth talks=N` writes OpenPose JSON (one file a frame); `tgt ingest source=openpose` then
reads it with `workers` pool workers while the driver's RSS and the largest worker's RSS are sampled every
0.05 s (psutil). The table gives both peaks and, between the smallest and the largest corpus, the driver's
growth per input file: memory bounded by one video shows as a growth near zero (the segment rows and report
rows that remain grow with the videos, not the frames). The load is printed: the machine may be shared.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import psutil

REPO = Path(__file__).resolve().parents[1]


def tgt(args: list[str]) -> subprocess.Popen:
    """A tgt command whose output goes to a temporary file (a pipe nobody reads while it runs could fill up)."""
    log = tempfile.TemporaryFile("w+b")
    proc = subprocess.Popen([sys.executable, "-m", "tgt_dataset.cli", *args, "log_level=WARNING"],
                            env={**os.environ, "PYTHONPATH": str(REPO)}, stdout=log, stderr=subprocess.STDOUT)
    proc.log = log
    return proc


def output(proc: subprocess.Popen) -> str:
    proc.log.seek(0)
    return proc.log.read().decode(errors="replace")[-2000:]


def peaks(proc: subprocess.Popen) -> tuple[int, int]:
    """(driver, largest worker) peak RSS in bytes while proc runs."""
    driver = worker = 0
    p = psutil.Process(proc.pid)
    while proc.poll() is None:
        try:
            driver = max(driver, p.memory_info().rss)
            for c in p.children(recursive=True):
                try:
                    worker = max(worker, c.memory_info().rss)
                except psutil.Error:
                    pass
        except psutil.Error:
            pass
        time.sleep(0.05)
    return driver, worker


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--talks", type=int, nargs="+", default=[4, 40])
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--work", default=None, help="keep the corpora here (default: a temporary folder)")
    a = ap.parse_args()
    work = Path(a.work or tempfile.mkdtemp(prefix="bench-ingest-memory-"))
    rows = []
    for n in sorted(a.talks):
        synth = work / f"synth{n}"
        if not (synth / "openpose").is_dir():
            s = tgt(["synth", f"talks={n}", f"out={synth}", f"workers={a.workers}", "overwrite=true"])
            if s.wait():
                sys.exit(f"tgt synth talks={n} failed:\n{output(s)}")
        files = sum(len(fs) for _, _, fs in os.walk(synth / "openpose"))
        out = work / f"corpus{n}"
        proc = tgt(["ingest", "source=openpose", f"input={synth}/openpose", f"out={out}", f"workers={a.workers}",
                    "overwrite=true"])
        driver, worker = peaks(proc)
        if proc.returncode:
            sys.exit(f"tgt ingest failed:\n{output(proc)}")
        frames = json.loads((out / "_stage.json").read_text())["counts"]["frames"]
        rows.append((n, files, frames, driver, worker))
    print(f"tgt ingest source=openpose, workers={a.workers}, load {os.getloadavg()[0]:.1f}")
    print(f"| {'talks':>5} | {'input files':>11} | {'frames':>7} | {'driver peak MiB':>15} | {'largest worker MiB':>18} |")
    print(f"|{'-' * 7}|{'-' * 13}|{'-' * 9}|{'-' * 17}|{'-' * 20}|")
    for n, files, frames, driver, worker in rows:
        print(f"| {n:>5} | {files:>11,} | {frames:>7,} | {driver / 2 ** 20:>15.1f} | {worker / 2 ** 20:>18.1f} |")
    if len(rows) > 1:
        (_, f0, _, d0, _), (_, f1, _, d1, _) = rows[0], rows[-1]
        print(f"driver growth: {(d1 - d0) / max(f1 - f0, 1):.0f} bytes per input file "
              f"({(d1 - d0) / 2 ** 20:+.1f} MiB for {f1 - f0:,} more files)")


if __name__ == "__main__":
    main()
