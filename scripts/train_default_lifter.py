"""Train the packaged default lifter (tgt_dataset/models/lifter) from the embedded synthetic motion.

    .venv/bin/python scripts/train_default_lifter.py                 # train, install, evaluate, write the card
    .venv/bin/python scripts/train_default_lifter.py --stage card    # only re-measure the installed lifter's card
    .venv/bin/python scripts/train_default_lifter.py --out /tmp/l    # the same elsewhere (to compare bytes)

What it runs, each step the `tgt` command a user would type:
1. `tgt synth talks=TALKS seed=SEED`: the synthetic TED-like corpus; its true 3D is the training motion;
2. `tgt train lifter data=[<that>/corpus] seed=SEED` with the budget below (the temporal model of
   configs/train_lifter.yaml, fewer steps per epoch and epochs than the default so that it trains in under
   20 minutes on 2 shared cores);
3. `tgt synth talks=HELDOUT_TALKS seed=SEED+1`: a held-out corpus (other speakers' bodies, other talks) for
   the card: `tgt eval lifter` on its true 3D and `tgt lift` of its detector 2D against that truth;
4. `tgt eval lifter input=<BVH>` on the real BVH files in ../shared/realdata/mocap/ (never in training),
   resampled to 15, 25, 30, 60 and 120 fps (the frame-rate check of docs/lifting.md, "Packaged lifter").

The lifter's defining files (model.pt, lifter.json) go into the package with card.json (data, seed, command,
commit, figures) and LIFTER_CARD.md. Same seed, same code: the same weights (CPU, one thread).
"""

from __future__ import annotations

import argparse
import hashlib
import json
import shutil
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

SEED = 4711  # not a seed the demo (0, +1000s) or the documented checks use
TALKS = 20
HELDOUT_TALKS = 6
# the training budget: 8 epochs of 150 batches of 64 windows (about 15 min on 2 shared cores), early stopping as configured
# hanging, swinging arms (augment.moving_arm_prob, rest_arm_share): the synthetic speakers always hold their hands in
# front; real speakers also let them hang (docs/lifting.md, "Packaged lifter"; chosen on synthetic held-out motion)
TRAIN_ARGS = ["max_epochs=8", "steps_per_epoch=150", "threads=1", "augment.moving_arm_prob=0.2",
              "augment.rest_arm_share=1.0"]
RATES = (15, 25, 30, 60, 120)
REALDATA = ROOT.parent / "shared" / "realdata" / "mocap"
BVH_FILES = ("pymo_AV_8Walk_Meredith_HVHA_Rep1.bvh", "dme_blender_example.bvh")
KINECT = ROOT.parent / "shared" / "realdata" / "kinect_laban" / "captures"  # 3 real talking-gesture captures


def tgt(*argv: str) -> None:
    from tgt_dataset.commands import run

    print("+ tgt " + " ".join(argv), flush=True)
    code = run(list(argv))
    if code:
        raise SystemExit(f"tgt {argv[0]} failed ({code})")


def sha256(path: Path) -> str:
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()


def install_config(src: Path, dst: Path) -> None:
    """lifter.json as trained, its training corpus named by the command that makes it (not a temp path)."""
    cfg = json.loads(src.read_text())
    cfg.setdefault("data", {})["corpora"] = [f"tgt synth talks={TALKS} seed={SEED} (corpus/)"]
    dst.write_text(json.dumps(cfg, indent=2, sort_keys=True) + "\n")


def real_figures(model_dir: Path) -> dict:
    """The real BVH files at each rate (resampled from their 120 fps), exact and noisy 2D."""
    from tgt_dataset.lifting.rate import rate_check

    out = {}
    files = [REALDATA / f for f in BVH_FILES if (REALDATA / f).is_file()]
    if not files:
        return {"skipped": f"{REALDATA} is absent"}
    for noisy in (False, True):
        rows = rate_check(model_dir, files, RATES, noisy=noisy)
        out["noisy" if noisy else "exact"] = rows
    out["files"] = [f.name for f in files]
    out["per_file"] = per_file_figures(model_dir, files + ([KINECT] if KINECT.is_dir() else []))
    return out


def per_file_figures(model_dir: Path, inputs: list[Path]) -> list[dict]:
    """`tgt eval lifter input=<it>` with every default (exact 2D, thinned to 25 fps or below, the packaged
    lifter, the whole `tgt lift` chain): the issue's check, one row per real file (or folder)."""
    from tgt_dataset.lifting.stage import run_eval_lifter

    rows = []
    for p in inputs:
        res = run_eval_lifter(model_dir, [p], device="cpu")
        rows.append({"input": p.name, "mpjpe_mm": res.mpjpe_mm["lifter"], "p_mpjpe_mm": res.p_mpjpe_mm["lifter"],
                     "jerk_ratio": res.jerk_ratio["lifter"], "accel_ratio": res.accel_ratio["lifter"],
                     "fps": res.fps, "poses": res.poses})
    return rows


def heldout_figures(model_dir: Path, heldout: Path, work: Path) -> dict:
    from tgt_dataset.lifting.stage import run_eval_lifter, run_lift
    from tgt_dataset.lifting.lift import LiftParams

    res = run_eval_lifter(model_dir, [heldout / "corpus"], device="cpu")
    noisy = run_eval_lifter(model_dir, [heldout / "corpus"], device="cpu", noisy=True)
    tgt("ingest", "source=synth", f"input={heldout}", f"out={work / 'ho_corpus'}", "workers=1", "overwrite=true")
    rep = run_lift(work / "ho_corpus", model_dir, work / "ho_lifted", LiftParams(), truth_dir=heldout / "corpus",
                   device="cpu", progress=False, overwrite=True)
    r = rep[rep["truth_frames"] > 0]
    return {
        "eval_exact": {"mpjpe_mm": res.mpjpe_mm["lifter"], "p_mpjpe_mm": res.p_mpjpe_mm["lifter"],
                       "jerk_ratio": res.jerk_ratio["lifter"], "poses": res.poses},
        "eval_noisy": {"mpjpe_mm": noisy.mpjpe_mm["lifter"], "p_mpjpe_mm": noisy.p_mpjpe_mm["lifter"],
                       "jerk_ratio": noisy.jerk_ratio["lifter"], "poses": noisy.poses},
        "lift_detector_2d": {"segments": int(len(r)), "mpjpe_mm": float(r["truth_mpjpe_mm"].mean()),
                             "p_mpjpe_mm": float(r["truth_p_mpjpe_mm"].mean()),
                             "jerk_ratio": float(r["jerk"].mean() / r["jerk_true"].mean())},
    }


def card_md(info: dict) -> str:
    f = info["figures"]
    lines = [
        "# The packaged default lifter",
        "",
        "Used by `tgt lift`, `tgt eval lifter` (and anything else that takes `lifter=`) when `lifter=` is not given",
        "and the workspace holds no lifter of its own (docs/lifting.md, \"Packaged lifter\").",
        "",
        f"- Model: temporal, receptive field {info['receptive_field']} frames at {info['fps']:.0f} fps, "
        f"{info['parameters']:,} parameters; `model.pt` sha256 {info['sha256']['model.pt'][:16]}...",
        f"- Data: synthetic only, `tgt synth talks={info['talks']} seed={info['seed']}` (its true 3D; "
        f"{info['train_poses']:,} training frames), validation on 20 % of its speakers; each training window's "
        "arms varied (mirror, proportions, rotations) and, with probability 0.2 per arm, replaced by a hanging, "
        "swinging one (`augment.moving_arm_prob`).",
        f"- Training: `tgt train lifter data=[<synth>/corpus] seed={info['seed']} {' '.join(TRAIN_ARGS)}`; "
        f"{info['epochs']} epochs, best validation MPJPE {info['best_val_mpjpe_mm']:.1f} mm; "
        f"{info['train_seconds']:.0f} s on 2 shared CPU cores.",
        f"- Command: `{info['command']}`; git {info['git_commit'][:10]}; torch {info['torch']}.",
        "",
        f"## Held-out synthetic talks (`tgt synth talks={info['heldout_talks']} seed={info['seed'] + 1}`, "
        "never in training; synthetic)",
    ]
    h = f["heldout"]
    lines += [
        f"- `tgt eval lifter` on its true 3D, exact 2D: MPJPE {h['eval_exact']['mpjpe_mm']:.1f} mm, P-MPJPE "
        f"{h['eval_exact']['p_mpjpe_mm']:.1f} mm, jerk ratio {h['eval_exact']['jerk_ratio']:.2f}",
        f"- the same with detector-like noise: {h['eval_noisy']['mpjpe_mm']:.1f} / {h['eval_noisy']['p_mpjpe_mm']:.1f}"
        f" mm, jerk ratio {h['eval_noisy']['jerk_ratio']:.2f}",
        f"- `tgt lift` of its synthetic detector 2D against its truth ({h['lift_detector_2d']['segments']} segments): "
        f"{h['lift_detector_2d']['mpjpe_mm']:.1f} / {h['lift_detector_2d']['p_mpjpe_mm']:.1f} mm, jerk ratio "
        f"{h['lift_detector_2d']['jerk_ratio']:.2f}",
        "",
        "## Real motion capture never seen in training (../shared/realdata/mocap/ BVH, kinect_laban/captures)",
    ]
    r = f["real"]
    if "skipped" in r:
        lines.append(f"- skipped: {r['skipped']}")
    else:
        lines.append(f"Files: {', '.join(r['files'])} (a walk and a CMU-rig example; not co-speech).")
        lines.append("")
        lines.append("`tgt eval lifter input=<file>` (every default: exact 2D, held-out cameras, the `tgt lift` chain; "
                     "the issue's bar: P-MPJPE at most 45 mm, jerk ratio 0.8-1.2); measured, never tuned on:")
        lines.append("")
        lines.append("| input | fps | MPJPE mm | P-MPJPE mm | jerk ratio | acceleration ratio |")
        lines.append("|---|---:|---:|---:|---:|---:|")
        for row in r.get("per_file", []):
            lines.append(f"| {row['input']} | {row['fps']:.0f} | {row['mpjpe_mm']:.1f} | {row['p_mpjpe_mm']:.1f} | "
                         f"{row['jerk_ratio']:.2f} | {row['accel_ratio']:.2f} |")
        lines.append("")
        lines.append("The BVH files resampled to each rate (`rate.rate_check`, one camera per 10 s):")
        lines.append("")
        lines.append("| fps | 2D | MPJPE mm | P-MPJPE mm | jerk ratio | acceleration ratio |")
        lines.append("|---:|---|---:|---:|---:|---:|")
        for kind in ("exact", "noisy"):
            for row in r[kind]:
                lines.append(f"| {row['fps']} | {kind} | {row['mpjpe_mm']:.1f} | {row['p_mpjpe_mm']:.1f} | "
                             f"{row['jerk_ratio']:.2f} | {row['accel_ratio']:.2f} |")
    return "\n".join(lines) + "\n"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--out", type=Path, default=ROOT / "tgt_dataset" / "models" / "lifter")
    ap.add_argument("--stage", choices=("all", "train", "card"), default="all")
    ap.add_argument("--work", type=Path, default=None, help="keep the intermediate corpora here (default: temp)")
    args = ap.parse_args()
    import torch

    tmp = Path(tempfile.mkdtemp(prefix="tgt_default_lifter_")) if args.work is None else args.work
    tmp.mkdir(parents=True, exist_ok=True)
    try:
        trained = tmp / "lifter"
        if args.stage in ("all", "train"):
            if not (tmp / "synth" / "corpus" / "_stage.json").is_file():  # --work kept from an earlier run: reused
                tgt("synth", f"talks={TALKS}", f"seed={SEED}", f"out={tmp / 'synth'}", "workers=1", "progress=false")
            t0 = time.perf_counter()
            tgt("train", "lifter", f"data=[{tmp / 'synth'}/corpus]", f"out={trained}", f"seed={SEED}", *TRAIN_ARGS,
                "overwrite=true")
            seconds = time.perf_counter() - t0
            args.out.mkdir(parents=True, exist_ok=True)
            shutil.copyfile(trained / "model.pt", args.out / "model.pt")
            install_config(trained / "lifter.json", args.out / "lifter.json")
            (args.out / "training.json").write_text(json.dumps({"train_seconds": seconds}, indent=2) + "\n")
        if args.stage in ("all", "card"):
            from tgt_dataset.lifting.model import Lifter, n_parameters

            lifter = Lifter.load(args.out, "cpu")
            hist = json.loads((args.out / "training.json").read_text())
            tgt("synth", f"talks={HELDOUT_TALKS}", f"seed={SEED + 1}", f"out={tmp / 'heldout'}", "workers=1",
                "progress=false", "overwrite=true")
            from tgt_dataset.provenance import git_commit

            commit = git_commit()  # "+dirty" when the tree differs from HEAD
            res = lifter.extras.get("result", {})
            info = {
                "what": "the packaged default lifter of tgt (docs/lifting.md, Packaged lifter)",
                "data": f"tgt synth talks={TALKS} seed={SEED} (synthetic only)", "talks": TALKS, "seed": SEED,
                "heldout_talks": HELDOUT_TALKS, "command": "python scripts/train_default_lifter.py",
                "train_args": TRAIN_ARGS, "git_commit": commit, "torch": torch.__version__,
                "receptive_field": lifter.arch.get("receptive_field"), "fps": lifter.fps,
                "parameters": n_parameters(lifter.net), "train_seconds": hist["train_seconds"],
                "epochs": res.get("best_epoch"), "best_val_mpjpe_mm": res.get("best_val_mpjpe_mm", float("nan")),
                "train_poses": res.get("train_poses", 0),
                "sha256": {n: sha256(args.out / n) for n in ("model.pt", "lifter.json")},
                "figures": {"heldout": heldout_figures(args.out, tmp / "heldout", tmp),
                            "real": real_figures(args.out)},
            }
            info["epochs"] = len(json.loads((trained / "history.json").read_text())["epoch"]) \
                if (trained / "history.json").is_file() else info["epochs"]
            (args.out / "card.json").write_text(json.dumps(info, indent=2, sort_keys=True) + "\n")
            (args.out / "LIFTER_CARD.md").write_text(card_md(info))
            print(card_md(info))
    finally:
        if args.work is None:
            shutil.rmtree(tmp, ignore_errors=True)


if __name__ == "__main__":
    main()
