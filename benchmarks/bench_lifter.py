"""Lifter speed and quality.

1. Inference: poses lifted per second on the CPU (or GPU) in batches, the network's FLOPs per pose and the
   fraction of the machine's peak that reaches.
2. Training: seconds per step and per epoch, and a full `train_lifter` run on a synthetic corpus.
3. Quality: that lifter on real motion capture (../shared/realdata: Kinect captures, BVH, Human3.6M frames)
   next to the two references.

    .venv/bin/python benchmarks/bench_lifter.py [--synth DIR] [--talks 8] [--quick] [--threads N]

--synth: a `tgt synth` output (made with --talks talks in a temporary folder when absent).
--quick: inference and step timings only. Peak FLOP/s assumes AVX-512 with two FMA units per core
(64 FP32 FLOP per cycle per core) at the clock /proc/cpuinfo reports; pass --peak-gflops to override.
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import torch

ROOT = Path(__file__).resolve().parents[1]
REAL = ROOT.parent / "shared" / "realdata"
sys.path.insert(0, str(ROOT))

from tgt_dataset.lifting.data import INPUT_JOINTS, OUTPUT_JOINTS, read_motion_corpus, split_clips  # noqa: E402
from tgt_dataset.lifting.evaluate import evaluate_lifter, read_eval_motion  # noqa: E402
from tgt_dataset.lifting.model import LifterNet, flops_per_frame, n_parameters, resolve_device  # noqa: E402
from tgt_dataset.lifting.train import TrainParams, train_lifter  # noqa: E402


def cpu_peak_gflops(threads: int) -> float:
    mhz = 0.0
    flags = ""
    for line in Path("/proc/cpuinfo").read_text().splitlines():
        if line.startswith("cpu MHz") and not mhz:
            mhz = float(line.split(":")[1])
        if line.startswith("flags") and not flags:
            flags = line
    per_cycle = 64 if "avx512f" in flags else 32 if "avx2" in flags else 8
    return threads * per_cycle * mhz / 1000.0


def bench_inference(device, hidden: int, batches=(1, 64, 1024, 8192), repeats: int = 5):
    net = LifterNet(2 * len(INPUT_JOINTS), 3 * len(OUTPUT_JOINTS), hidden=hidden).to(device).eval()
    flops = flops_per_frame(net)
    rows = []
    with torch.no_grad():
        for b in batches:
            x = torch.randn(b, 2 * len(INPUT_JOINTS), device=device)
            for _ in range(2):
                net(x)
            n = max(repeats, int(20000 // b))
            t = time.perf_counter()
            for _ in range(n):
                net(x)
            if device.type == "cuda":
                torch.cuda.synchronize()
            dt = (time.perf_counter() - t) / n
            rows.append((b, b / dt, b * flops / dt / 1e9))
    return n_parameters(net), flops, rows


def _bench_lifters(device, hidden: int, channels: int, receptive_field: int):
    """Random-weight frame and temporal lifters (same cost as trained ones)."""
    from tgt_dataset.lifting.data import Standardiser
    from tgt_dataset.lifting.model import Lifter
    from tgt_dataset.lifting.temporal import TemporalParams

    std = Standardiser(np.zeros(22), np.ones(22), np.zeros(36), np.full(36, 0.1))
    mean = np.zeros((13, 3))
    mean[1:, 1] = np.linspace(0.2, 0.7, 12)
    mean[[5, 8], 0] = 0.18, -0.18
    frame = Lifter.new(hidden, 2, 0.5, std, [True] * 12, mean, True, device)
    frame.xy_from_2d = True
    temporal = Lifter.new_temporal(TemporalParams(channels=channels, receptive_field=receptive_field), std,
                                   [True] * 12, mean, True, device)
    return frame, temporal, mean


def bench_pipeline(device, hidden: int, channels: int = 256, receptive_field: int = 27):
    """poses/s of Lifter.predict (frame model) and frames/s of lift_clip (the whole `tgt lift` chain of one
    clip) for each model with the filters that matter."""
    from tgt_dataset.lifting.data import make_views
    from tgt_dataset.lifting.lift import LiftParams, lift_clip

    rng = np.random.default_rng(0)
    frame, temporal, mean = _bench_lifters(device, hidden, channels, receptive_field)
    poses = np.repeat(mean[None], 8192, 0) + rng.normal(0, 0.05, (8192, 13, 3))
    poses[:, 0] = 0
    uv = make_views(poses, np.ones((8192, 13), bool), rng).uv
    frame.predict(uv[:256])
    t = time.perf_counter()
    frame.predict(uv)
    e2e = len(uv) / (time.perf_counter() - t)
    clip = {}
    n = 2000
    for name, lifter, params in (
            ("frame, savgol 3D (the former default)", frame, LiftParams(smooth_3d="savgol")),
            ("frame, whittaker 3D", frame, LiftParams(smooth_3d="whittaker")),
            ("temporal, no filter", temporal, LiftParams(smooth_3d="none")),
            ("temporal, whittaker 3D", temporal, LiftParams(smooth_3d="whittaker")),
            ("temporal, whittaker 2D + 3D", temporal, LiftParams(smooth_2d="whittaker", smooth_3d="whittaker")),
            ("temporal, one-euro 3D", temporal, LiftParams(smooth_3d="one_euro"))):
        lift_clip(lifter, uv[:200], np.ones((200, 13)), params)
        best = 0.0
        for _ in range(3):
            t = time.perf_counter()
            lift_clip(lifter, uv[:n], np.ones((n, 13)), params)
            best = max(best, n / (time.perf_counter() - t))
        clip[name] = best
    return e2e, clip


def bench_steps(device, hidden: int, batch: int = 64, steps: int = 40) -> float:
    net = LifterNet(2 * len(INPUT_JOINTS), 3 * len(OUTPUT_JOINTS), hidden=hidden).to(device)
    opt = torch.optim.Adam(net.parameters(), 1e-3, fused=True)
    x = torch.randn(batch, 2 * len(INPUT_JOINTS), device=device)
    y = torch.randn(batch, 3 * len(OUTPUT_JOINTS), device=device)
    for i in range(steps + 5):
        if i == 5:
            t = time.perf_counter()
        opt.zero_grad()
        torch.nn.functional.mse_loss(net(x), y).backward()
        opt.step()
    return (time.perf_counter() - t) / steps


def real_sets() -> dict[str, list[Path]]:
    if not REAL.is_dir():
        return {}
    return {
        "Kinect v2 (3 captures, 30 fps)": sorted((REAL / "kinect_laban" / "captures").glob("*.csv")),
        "BVH walk (PyMO, 120 fps)": [REAL / "mocap" / "pymo_AV_8Walk_Meredith_HVHA_Rep1.bvh"],
        "BVH example (deep-motion-editing)": [REAL / "mocap" / "dme_blender_example.bvh"],
        "Human3.6M (4 frames)": [REAL / "mocap" / "h36m_format" / "test_h36m_body3d.npz"],
    }


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--synth", type=Path)
    ap.add_argument("--talks", type=int, default=8)
    ap.add_argument("--hidden", type=int, default=1024)
    ap.add_argument("--channels", type=int, default=128)
    ap.add_argument("--receptive-field", type=int, default=27)
    ap.add_argument("--max-epochs", type=int, default=40)
    ap.add_argument("--threads", type=int, default=0)
    ap.add_argument("--device", default="auto")
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--peak-gflops", type=float)
    args = ap.parse_args()
    if args.threads:
        torch.set_num_threads(args.threads)
    device = resolve_device(args.device)
    threads = torch.get_num_threads()
    print(f"device {device}, torch {torch.__version__}, {threads} CPU thread(s), load average "
          f"{os.getloadavg()[0]:.1f}")

    params, flops, rows = bench_inference(device, args.hidden)
    peak = args.peak_gflops or (cpu_peak_gflops(threads) if device.type == "cpu" else float("nan"))
    print(f"\nInference: hidden {args.hidden}, {params:,} parameters, {flops / 1e6:.2f} MFLOP per pose "
          f"(multiply-add = 2), peak {peak:.0f} GFLOP/s assumed")
    print(f"| batch | poses/s | GFLOP/s | % of peak |\n|---:|---:|---:|---:|")
    for b, fps, gf in rows:
        print(f"| {b} | {fps:,.0f} | {gf:.1f} | {100 * gf / peak:.1f}% |")
    e2e, clip = bench_pipeline(device, args.hidden, args.channels, args.receptive_field)
    _, temporal, _ = _bench_lifters(device, args.hidden, args.channels, args.receptive_field)
    print(f"\nTemporal network: {args.channels} channels, receptive field {args.receptive_field}, "
          f"{n_parameters(temporal.net):,} parameters, {flops_per_frame(temporal.net) / 1e6:.2f} MFLOP per frame")
    print(f"\nEnd to end (random weights, same cost): frame Lifter.predict on 8192 poses {e2e:,.0f} poses/s "
          f"(normalise, z-score, network, back-projection)")
    print("lift_clip on a 2000-frame clip (outlier tests, gap filling, network, filters, reprojection), best of 3:")
    print("| model, filters | frames/s |\n|---|---:|")
    for name, fps in clip.items():
        print(f"| {name} | {fps:,.0f} |")
    step = bench_steps(device, args.hidden)
    print(f"\nTraining step (batch 64, fused Adam): {1000 * step:.1f} ms -> {64 / step:,.0f} poses/s, "
          f"{500 * step:.1f} s per 500-step epoch (view generation not included)")
    if args.quick:
        return

    synth = args.synth
    if synth is None:
        synth = Path(tempfile.mkdtemp(prefix="bench-lifter-")) / "synth"
        t = time.perf_counter()
        subprocess.run([str(ROOT / ".venv" / "bin" / "tgt"), "synth", f"out={synth}", f"talks={args.talks}",
                        "seed=0", "progress=false"], check=True, stdout=subprocess.DEVNULL)
        print(f"\nmade the synthetic corpus ({args.talks} talks) in {time.perf_counter() - t:.0f} s: {synth}")
    clips = read_motion_corpus(synth / "corpus" if (synth / "corpus").is_dir() else synth)
    train, val = split_clips(clips, 0.2, 0)
    p = TrainParams(hidden=args.hidden, max_epochs=args.max_epochs, device=str(device))
    t = time.perf_counter()
    lifter, h = train_lifter(train, val, p, progress=False)
    dt = time.perf_counter() - t
    print(f"\nTraining on {h['train_poses']:,} synthetic poses ({len(train)} clips; validation {len(val)} clips "
          f"of other speakers): {len(h['epoch'])} epochs in {dt:.0f} s ({dt / len(h['epoch']):.1f} s/epoch), "
          f"best val MPJPE {h['best_val_mpjpe_mm']:.1f} mm at epoch {h['best_epoch']}"
          f"{' (early stop)' if h['stopped_early'] else ''}")

    sets = {"synthetic, held-out speakers": val, **{k: [c for f in v for c in read_eval_motion(f)]
                                                    for k, v in real_sets().items()}}
    print("\nQuality (held-out cameras, mm). Columns: MPJPE / P-MPJPE")
    print("| motion | poses | lifter | mean pose | 2D + mean depth | 2D (trunk scale) + mean depth | lifter, noisy 2D "
          "| lifter, upper-body mode |")
    print("|---|---:|---:|---:|---:|---:|---:|---:|")
    from tgt_dataset.lifting.temporal import TemporalNoise
    for name, cl in sets.items():
        r = evaluate_lifter(lifter, cl)
        rn = evaluate_lifter(lifter, cl, noise=TemporalNoise(upper_body_prob=0.0))
        ru = evaluate_lifter(lifter, cl, upper_body=True)

        def f(res, m="lifter"):
            return f"{res.mpjpe_mm[m]:.0f} / {res.p_mpjpe_mm[m]:.0f}"
        print(f"| {name} | {r.poses} | {f(r)} | {f(r, 'mean pose')} | {f(r, '2D + mean depth')} | "
              f"{f(r, '2D (trunk scale) + mean depth')} | {f(rn)} | {f(ru)} |")


if __name__ == "__main__":
    main()
