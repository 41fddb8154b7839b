"""Train the packaged FGD feature extractor (evaluation/models/fgd) from the embedded synthetic motion.

    .venv/bin/python scripts/train_default_fgd.py            # writes evaluation/models/fgd/
    .venv/bin/python scripts/train_default_fgd.py --out /tmp/fgd_check   # the same elsewhere (to compare)

What it runs, each step the `tgt` command a user would type:
1. `tgt synth talks=TALKS seed=SEED`: the synthetic TED-like corpus (its true 3D is the training motion);
2. `tgt train fgd-ae corpus=<that>/corpus seed=SEED`: the autoencoder of configs/train_fgd_ae.yaml, on the
   corpus's train split (80 % of the speakers);
3. `tgt synth talks=HELDOUT_TALKS seed=SEED+1`: a held-out corpus (other speakers, talks and texts) for the
   card's figures: reconstruction error, and FGD between two halves of its truth (by talk) and against that truth
   jittered, made stiller and with the arms swapped.

The extractor's defining files (model.pt, fgd_ae.json) are copied into the package with its segments.json (the
fingerprints of the training clips, so `tgt eval motion` refuses a corpus holding one of them), training.json
(data, seed, command, commit, figures) and CARD.md. Same seed, same code: the same weights (CPU, one thread).
"""

from __future__ import annotations

import argparse
import json
import shutil
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

SEED = 92741  # not a seed the demo or the documented checks use (0, 77, 123, 321, 555, 777, 999, +1000s)
TALKS = 40
HELDOUT_TALKS = 8


def tgt(*argv: str) -> None:
    from tgt_dataset.commands import run

    print("+ tgt " + " ".join(argv), flush=True)
    code = run(list(argv))
    if code:
        raise SystemExit(f"tgt {argv[0]} failed ({code})")


def figures(model_dir: Path, heldout: Path, seed: int) -> dict:
    import torch

    from evaluation.fgd import FGDModel, windows
    from tgt_dataset.corpus import read_corpus
    from tgt_dataset.skeletons import CANONICAL

    model = FGDModel.load(model_dir)
    c = read_corpus(heldout)
    by_video: dict[str, list] = {}
    for s in c.segments():
        if c.has_poses(s.id) and "3d" in c.streams(s.id):
            by_video.setdefault(s.video, []).append(np.asarray(c.pose(s.id, "3d").positions, np.float64))
    videos = sorted(by_video)
    a = [m for v in videos[0::2] for m in by_video[v]]
    b = [m for v in videos[1::2] for m in by_video[v]]
    rng = np.random.default_rng(seed)
    jitter = [m + rng.normal(0, 0.01, m.shape) for m in b]  # 1 cm per coordinate and frame
    stiller = [m.mean(0, keepdims=True) + 0.5 * (m - m.mean(0, keepdims=True)) for m in b]
    swap = np.arange(CANONICAL.n_joints)
    for x, y in (("l_elbow", "r_elbow"), ("l_wrist", "r_wrist")):
        i, j = CANONICAL.index(x), CANONICAL.index(y)
        swap[i], swap[j] = j, i
    swapped = [m[:, swap] for m in b]  # left and right forearms exchanged: a body no speaker has
    w = np.concatenate([windows(m, model.cfg.window, model.cfg.stride) for m in a + b])
    z = (w - model.mean) / model.std
    z[..., model.constant_features()] = 0.0
    with torch.no_grad():
        x = torch.from_numpy(z.astype(np.float32))
        rec = float(torch.nn.functional.mse_loss(model.net(x), x))
    return {
        "heldout_clips": len(a) + len(b), "heldout_windows": int(len(w)),
        "heldout_reconstruction_mse_zscored": round(rec, 4),
        "fgd_truth_half_vs_half": round(model.fgd(a, b), 2),
        "fgd_truth_vs_jittered_1cm": round(model.fgd(a, jitter), 2),
        "fgd_truth_vs_half_amplitude": round(model.fgd(a, stiller), 2),
        "fgd_truth_vs_forearms_swapped": round(model.fgd(a, swapped), 2),
    }


def card_md(info: dict) -> str:
    f, d = info["figures"], info["data"]
    return "\n".join([
        "# Packaged FGD feature extractor" + (f", training seed {info['train_seed']} (the ranking check's; "
                                              "evaluation/models/fgd_seeds)" if info.get("train_seed") != d["seed"]
                                              else ""), "",
        "The motion autoencoder behind `tgt eval motion`'s FGD when `fgd_ae=` is not given (evaluation/fgd.py; "
        "windows of 32 frames of the 13 canonical joints, root-relative, at 25 fps; 32-dimensional latent).", "",
        "## Data",
        f"- **Synthetic only**: the true 3D of `tgt synth talks={d['talks']} seed={d['seed']}` "
        f"({d['train_segments']} clips of its train split, {d['train_windows']} windows); no real motion.",
        "- Its training clips' fingerprints are in `segments.json`: `tgt eval motion` refuses to evaluate a corpus "
        "that holds one of them.", "",
        "## How it was made",
        f"- Command: `{info['command']}` (seed {d['seed']}, configs/train_fgd_ae.yaml defaults: "
        f"{info['config']['epochs']} epochs, batch {info['config']['batch']}, lr {info['config']['lr']}).",
        f"- Code: git {info['git_commit'][:10]}; torch {info['torch']}; {info['seconds']:.0f} s on CPU.",
        f"- sha256 (model.pt + fgd_ae.json, evaluation/fgd_extractor.py): `{info['sha256']}`.", "",
        "## Figures (held-out synthetic corpus, `tgt synth talks="
        f"{d['heldout_talks']} seed={d['heldout_seed']}`, {f['heldout_clips']} clips, other speakers)",
        f"- final training loss (reconstruction MSE, z-scored): {info['final_loss']:.4f}; held-out: "
        f"{f['heldout_reconstruction_mse_zscored']:.4f}",
        f"- FGD, truth (half of the talks) against the other half: {f['fgd_truth_half_vs_half']:.2f}",
        f"- ... against that half jittered by 1 cm (per coordinate and frame): {f['fgd_truth_vs_jittered_1cm']:.2f}",
        f"- ... against that half at half its amplitude around its mean pose: {f['fgd_truth_vs_half_amplitude']:.2f}",
        f"- ... against that half with the left and right forearms swapped: "
        f"{f['fgd_truth_vs_forearms_swapped']:.2f}", "",
        "## Limits",
        "- Learnt from synthetic motion on the synthetic skeleton: on a real rig (BVH, lifted video) the values "
        "compare between workspaces and systems evaluated on the same corpus, not with the synthetic figures.",
        "- A coordinate that never moves in the training motion (the root; the synthetic hips' height) is left out "
        "(docs/evaluation.md, \"Constant coordinates\").", ""])


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--out", type=Path, default=ROOT / "evaluation" / "models" / "fgd")
    ap.add_argument("--seed", type=int, default=SEED)
    ap.add_argument("--train-seed", type=int, default=None,
                    help="the autoencoder's own seed (initialisation, batches); default --seed. The ranking check of "
                         "`tgt eval motion` uses extractors that differ only in this (evaluation/models/fgd_seeds)")
    ap.add_argument("--talks", type=int, default=TALKS)
    ap.add_argument("--heldout-talks", type=int, default=HELDOUT_TALKS)
    ap.add_argument("--work", type=Path, default=None, help="keep the intermediate corpora here (default: a temp dir)")
    args = ap.parse_args()
    import torch

    torch.set_num_threads(1)  # the same arithmetic on every machine
    from evaluation.fgd_extractor import CARD_FILE, DEFINING_FILES, extractor_sha256

    tmp = Path(args.work or tempfile.mkdtemp(prefix="tgt_fgd_"))
    synth, fgd, heldout = tmp / "synth", tmp / "fgd_ae", tmp / "heldout"
    t0 = time.perf_counter()
    common = [f"work={tmp}", "overwrite=true"]
    tgt("synth", f"out={synth}", f"talks={args.talks}", f"seed={args.seed}", "progress=false", *common)
    train_seed = args.seed if args.train_seed is None else args.train_seed
    tgt("train", "fgd-ae", f"corpus={synth}/corpus", f"out={fgd}", f"seed={train_seed}", *common)
    seconds = time.perf_counter() - t0
    tgt("synth", f"out={heldout}", f"talks={args.heldout_talks}", f"seed={args.seed + 1}", "progress=false", *common)
    out = args.out
    out.mkdir(parents=True, exist_ok=True)
    for name in DEFINING_FILES:
        shutil.copyfile(fgd / name, out / name)
    shutil.copyfile(fgd / "loss.png", out / "loss.png")
    seg = json.loads((fgd / "segments.json").read_text())
    seg["corpus"] = f"tgt synth talks={args.talks} seed={args.seed} (corpus/, not shipped)"
    (out / "segments.json").write_text(json.dumps(seg, indent=1, sort_keys=True) + "\n")
    losses = json.loads((fgd / "losses.json").read_text())
    meta = json.loads((fgd / "fgd_ae.json").read_text())
    stage = json.loads((fgd / "_stage.json").read_text())
    from tgt_dataset.provenance import git_commit

    commit = git_commit()  # "+dirty" when the tree differs from HEAD
    from evaluation.fgd import windows

    info = {
        "command": f".venv/bin/python scripts/train_default_fgd.py --seed {args.seed} --talks {args.talks}"
                   + (f" --train-seed {train_seed}" if train_seed != args.seed else ""),
        "train_seed": train_seed,
        "git_commit": commit or stage.get("git_commit", ""), "torch": torch.__version__, "seconds": seconds,
        "config": meta["config"], "final_loss": losses[-1], "losses": losses,
        "data": {"source": "tgt synth (embedded synthetic motion, true 3D)", "talks": args.talks, "seed": args.seed,
                 "split": seg["split"], "train_segments": len(seg["segments"]),
                 "train_windows": _count_windows(synth / "corpus", seg["segments"], meta["config"], windows),
                 "heldout_talks": args.heldout_talks, "heldout_seed": args.seed + 1},
        "figures": figures(fgd, heldout / "corpus", args.seed),
        "sha256": extractor_sha256(out),
    }
    (out / CARD_FILE).write_text(json.dumps(info, indent=1, sort_keys=True) + "\n")
    (out / "CARD.md").write_text(card_md(info))
    print(json.dumps(info["figures"], indent=1))
    print(f"packaged FGD extractor -> {out} (sha256 {info['sha256'][:12]})")
    if args.work is None:
        shutil.rmtree(tmp, ignore_errors=True)


def _count_windows(corpus_dir: Path, ids, cfg: dict, windows) -> int:
    from tgt_dataset.corpus import read_corpus

    c = read_corpus(corpus_dir)
    return int(sum(len(windows(c.pose(i, "3d").positions, cfg["window"], cfg["stride"])) for i in ids))


if __name__ == "__main__":
    main()
