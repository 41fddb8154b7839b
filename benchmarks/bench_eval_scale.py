"""Evaluation at scale: models and libraries from a lifted, crowd-annotated synthetic corpus (a `tgt demo`
workspace), evaluated on a disjoint synthetic corpus (another seed) in both conditions (TTS text, own speech),
ground truth / noise floor / ours / ours-paper / random / robot, mean ± sd over generation seeds. With
--true3d, the same evaluation with libraries cut from the training corpus's true 3D (`synth/corpus`, its own
gesture labels): the diagnosis of what the lifted 3D costs. Every figure is synthetic.

    .venv/bin/python benchmarks/bench_eval_scale.py --work /tmp/demo --heldout /tmp/heldout --true3d
    (--build-talks N first runs `tgt demo talks=N` into --work when it does not exist;
     --heldout-talks/--heldout-seed make the held-out corpus with `tgt synth` when it does not exist)
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
TGT = str(Path(sys.executable).with_name("tgt"))
MEASURES = (("acceleration", "accel m/s²", "{:.2f}"), ("jerk", "jerk m/s³", "{:.1f}"),
            ("speed_hellinger", "speed Hellinger", "{:.3f}"), ("fgd", "FGD", "{:.0f}"),
            ("fgd_arms", "FGD arms on one body", "{:.0f}"))


def run(args: list[str]) -> None:
    print("$ tgt " + " ".join(args), flush=True)
    subprocess.run([TGT] + args, check=True, cwd=ROOT)


def table(metrics: dict, title: str) -> str:
    out = [f"## {title}", ""]
    for cond, res in metrics["results"].items():
        sd = metrics.get("results_sd", {}).get(cond, {})
        gt = res["ground_truth"]
        out += [f"### {'held-out text, TTS speech' if cond == 'text' else 'held-out clips, own speech'}", "",
                "| system | " + " | ".join(m[1] for m in MEASURES) + " | accel / truth | jerk / truth |",
                "|---" * (len(MEASURES) + 3) + "|"]
        for system, r in res.items():
            cells = [(fmt.format(r[k]) + (f" ± {fmt.format(sd[system][k])}" if sd.get(system, {}).get(k) else ""))
                     if k in r else "–" for k, _, fmt in MEASURES]
            cells += [f"{r['acceleration'] / gt['acceleration']:.2f}×", f"{r['jerk'] / gt['jerk']:.2f}×"]
            out.append(f"| {system} | " + " | ".join(cells) + " |")
        out.append("")
    return "\n".join(out)


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--work", required=True, help="a `tgt demo` workspace (models, libraries, synth/)")
    ap.add_argument("--heldout", required=True, help="a `tgt synth` output disjoint from the workspace's corpus")
    ap.add_argument("--build-talks", type=int, default=0)
    ap.add_argument("--heldout-talks", type=int, default=8)
    ap.add_argument("--heldout-seed", type=int, default=77)
    ap.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2])
    ap.add_argument("--max-segments", type=int, default=0, help="0: every held-out clip")
    ap.add_argument("--true3d", action="store_true", help="also: libraries cut from the training corpus's true 3D")
    ap.add_argument("--out", default=None, help="where the eval artifacts go (default <work>/bench_eval_scale)")
    args = ap.parse_args()
    work, held = Path(args.work).resolve(), Path(args.heldout).resolve()
    out = Path(args.out or work / "bench_eval_scale")
    t0 = time.perf_counter()
    if args.build_talks and not work.exists():
        run(["demo", f"work={work}", f"talks={args.build_talks}"])
    if not held.exists():
        run(["synth", f"out={held}", f"talks={args.heldout_talks}", f"seed={args.heldout_seed}"])
    common = [f"work={work}", f"corpus={held}/corpus", f"audio_dir={held}/audio", "split=all",
              f"max_segments={args.max_segments}", "seeds=[" + ",".join(map(str, args.seeds)) + "]",
              "overwrite=true"]
    runs = [("lifted 3D, crowd labels (the real chain)", work / "libraries", out / "lifted")]
    if args.true3d:
        lib = out / "libraries_true3d"
        if not lib.exists():
            run(["build-libraries", f"work={work}", f"corpus={work}/synth/corpus", f"out={lib}", "progress=false"])
        runs.append(("true 3D, the synthetic corpus's own labels (diagnosis)", lib, out / "true3d"))
    report = []
    for title, lib, dest in runs:
        run(["eval", "motion", *common, f"libraries={lib}", f"out={dest}"])
        m = json.loads((dest / "metrics.json").read_text())
        report.append(table(m, f"{title}: {m['held_out']['evaluated_segments']} held-out clips, seeds {m['seeds']}"))
    print("\n" + "\n".join(report))
    print(f"(synthetic; {time.perf_counter() - t0:.0f} s)")


if __name__ == "__main__":
    main()
