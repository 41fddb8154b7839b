"""Speed of the motion module: Labanotation conversion, keyframe extraction, distance queries.

    python benchmarks/bench_motion.py [--frames 1000000] [--scores 3000]

Prints a table. Motion is synthetic Kinect-like arm movement (random smooth arm angles on a real body size);
the conversion and the keyframes are the same functions `tgt laban` runs."""

from __future__ import annotations

import argparse
import os
import platform
import time

import numpy as np

from tgt_dataset.motion.distance import ScoreBank
from tgt_dataset.motion.keyframes import total_keyframes
from tgt_dataset.motion.laban import CANONICAL_JOINTS, labanotation_from_positions
from tgt_dataset.motion.playback import arm_positions
from tgt_dataset.motion.scores import Score


def synthetic_motion(n_frames: int, seed: int = 0) -> np.ndarray:
    """(T, 13, 3) float32 canonical motion: smooth random arm angles, a slowly turning, swaying torso."""
    rng = np.random.default_rng(seed)
    knots = np.arange(0, n_frames + 30, 15)
    theta = np.stack([np.interp(np.arange(n_frames), knots, rng.uniform(10, 170, knots.size)) for _ in range(4)], 1)
    phi = np.stack([np.interp(np.arange(n_frames), knots, rng.uniform(-180, 180, knots.size)) for _ in range(4)], 1)
    pos = arm_positions(theta, phi)
    yaw = np.radians(20 * np.sin(np.arange(n_frames) / 300.0))
    c, s = np.cos(yaw)[:, None], np.sin(yaw)[:, None]
    x, z = pos[..., 0].copy(), pos[..., 2].copy()
    pos[..., 0], pos[..., 2] = c * x + s * z, -s * x + c * z
    return (pos + rng.normal(0, 0.003, pos.shape)).astype(np.float32)


def best_of(fn, repeats: int) -> float:
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return min(times)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--frames", type=int, default=1_000_000)
    ap.add_argument("--scores", type=int, default=3000)
    ap.add_argument("--repeats", type=int, default=5)
    args = ap.parse_args()

    pos = synthetic_motion(args.frames)
    times = 1 + 33.0 * np.arange(args.frames)
    j = CANONICAL_JOINTS
    rows = []

    t = best_of(lambda: labanotation_from_positions(pos, "canonical"), args.repeats)
    rows.append(("Labanotation conversion (one take)", f"{args.frames:,} frames", f"{args.frames / t:,.0f} frames/s"))

    t = best_of(lambda: total_keyframes(pos[:, j["wrist_l"]], pos[:, j["wrist_r"]], times), args.repeats)
    rows.append(("total keyframes (one take)", f"{args.frames:,} frames", f"{args.frames / t:,.0f} frames/s"))

    seg = 150  # LabanEditor-sized takes (5 s at 30 fps)
    n_seg = min(args.frames // seg, 2000)
    segs = [pos[i * seg:(i + 1) * seg] for i in range(n_seg)]

    def per_segment():
        for p in segs:
            labanotation_from_positions(p, "canonical")
            total_keyframes(p[:, j["wrist_l"]], p[:, j["wrist_r"]], times[:seg])
    t = best_of(per_segment, max(1, args.repeats // 2))
    rows.append(("conversion + keyframes per 5 s take", f"{n_seg:,} takes", f"{n_seg * seg / t:,.0f} frames/s"))

    rng = np.random.default_rng(1)
    scores = [Score.from_states(f"s{i}", 100.0 * np.arange(k), rng.integers(0, 26, size=(k, 4)))
              for i, k in enumerate(rng.integers(2, 16, size=args.scores))]
    t = best_of(lambda: ScoreBank(scores), 1)
    bank = ScoreBank(scores)
    queries = [rng.integers(0, 26, size=(int(k), 4)) for k in rng.integers(2, 16, size=20)]
    t_q = best_of(lambda: [bank.distances(q) for q in queries], args.repeats) / len(queries)
    rows.append(("Labanotation distance query", f"1 vs {args.scores:,} scores (2-15 keyframes)", f"{t_q * 1e3:.2f} ms"))
    rows.append(("  packing the bank (once)", f"{args.scores:,} scores", f"{t * 1e3:.1f} ms"))

    print(f"motion benchmark: {platform.processor() or platform.machine()}, {os.cpu_count()} CPUs, "
          f"numpy {np.__version__}")
    w = [max(len(r[i]) for r in rows) for i in range(3)]
    print(f"{'what'.ljust(w[0])}  {'size'.ljust(w[1])}  speed")
    for r in rows:
        print(f"{r[0].ljust(w[0])}  {r[1].ljust(w[1])}  {r[2]}")


if __name__ == "__main__":
    main()
