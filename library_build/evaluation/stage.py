"""`tgt train fgd-ae` and `tgt eval motion`: GENEA-style numerical comparison of ground truth, ours, random
and robot, on held-out text (TTS speech) and on the held-out clips' own speech."""

from __future__ import annotations

import json
import logging
from dataclasses import asdict
from pathlib import Path

import numpy as np

from tgt_dataset.artifacts import artifact_writer, read_stage
from tgt_dataset.corpus import read_corpus
from tgt_dataset.errors import TgtError
from tgt_dataset.provenance import sha256_input

from . import metrics as M
from .fgd import FGDConfig, FGDModel, train_autoencoder

log = logging.getLogger(__name__)


def corpus_motions(corpus_dir, stream: str = "3d", split: str | None = None) -> list[np.ndarray]:
    corpus = read_corpus(corpus_dir)
    out = []
    for seg in corpus.segments():
        if (split is None or seg.split == split) and corpus.has_poses(seg.id) and stream in corpus.streams(seg.id):
            out.append(corpus.pose(seg.id, stream).positions)
    if not out:
        raise TgtError(f"{corpus.path}: no segment has a {stream!r} pose stream")
    return out


def train_fgd_ae_command(cfg: dict) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    motions = corpus_motions(cfg["corpus"], cfg["stream"], split="train") \
        if _has_split(cfg["corpus"], "train") else corpus_motions(cfg["corpus"], cfg["stream"])
    fcfg = FGDConfig(window=int(cfg["window"]), stride=int(cfg["stride"]), latent=int(cfg["latent"]),
                     channels=int(cfg["channels"]), epochs=int(cfg["epochs"]), batch=int(cfg["batch"]),
                     lr=float(cfg["lr"]), seed=int(cfg["seed"]))
    model, losses = train_autoencoder(motions, fcfg)
    with artifact_writer(cfg["out"], "train_fgd_ae", inputs={"corpus": cfg["corpus"]}, config=cfg,
                         overwrite=cfg["overwrite"]) as w:
        model.save(w.path)
        fig, ax = plt.subplots(figsize=(5, 3))
        ax.plot(range(1, len(losses) + 1), losses)
        ax.set(xlabel="epoch", ylabel="reconstruction MSE (z-scored)", yscale="log", title="FGD autoencoder")
        fig.tight_layout()
        fig.savefig(w.file("loss.png"), dpi=100)
        plt.close(fig)
        w.write_json("losses.json", losses)
        w.counts.update(motions=len(motions), epochs=len(losses))
    print(f"trained the FGD autoencoder on {len(motions)} motions: final loss {losses[-1]:.4f} -> {cfg['out']}")


def _has_split(corpus_dir, split: str) -> bool:
    c = read_corpus(corpus_dir)
    return bool((c.segments_df["split"] == split).any())


def segment_speech(audio_dir, seg):
    """The clip's own speech: its video's WAV cut to the clip, words shifted to clip time."""
    import soundfile as sf

    from tgt_dataset.records import WordTiming

    wav = Path(audio_dir) / f"{seg.video}.wav"
    if not wav.is_file():
        return None
    info = sf.info(str(wav))
    a, b = int(seg.start * info.samplerate), int(seg.end * info.samplerate)
    audio, sr = sf.read(str(wav), start=a, stop=b, dtype="float32", always_2d=True)
    words = [WordTiming(w.text, max(0.0, w.start - seg.start), max(0.0, w.end - seg.start)) for w in seg.words]
    return audio[:, 0], sr, words


def system_metrics(motions: list[np.ndarray], gt: list[np.ndarray], fps: float, onsets: list[np.ndarray] | None,
                   fgd: FGDModel | None, aligned: bool) -> dict:
    gt_hist = M.speed_histogram(np.concatenate(gt), fps)
    out = {
        "acceleration": float(np.mean([M.average_acceleration(m, fps) for m in motions])),
        "jerk": float(np.mean([M.average_jerk(m, fps) for m in motions])),
        "speed_hellinger": M.hellinger(M.speed_histogram(np.concatenate(motions), fps), gt_hist),
        "diversity": float(np.mean([M.diversity(m) for m in motions])),
        "arm_angular_velocity": float(np.mean(np.concatenate([M.arm_angular_velocity(m, fps) for m in motions]))),
    }
    if onsets is not None:
        out["beat_align"] = float(np.nanmean([M.beat_align(m, fps, o) for m, o in zip(motions, onsets)]))
    if aligned:
        out["cca"] = float(np.nanmean([M.canonical_correlation(m, g) for m, g in zip(motions, gt)]))
    if fgd is not None:
        out["fgd"] = fgd.fgd(gt, motions)
    return out


def eval_motion_command(cfg: dict) -> None:
    from tgt_dataset.speech.keyframes import audio_keyframes

    from ..generate import GeneratorConfig
    from ..generate_stage import load_generator

    fps = float(cfg["fps"])
    corpus = read_corpus(cfg["corpus"])
    segs = [s for s in corpus.segments() if s.split == cfg["split"] and corpus.has_poses(s.id)
            and "3d" in corpus.streams(s.id)]
    if not segs:
        raise TgtError(f"{corpus.path}: no {cfg['split']!r} segment with 3D motion to evaluate on")
    segs = segs[: int(cfg["max_segments"])]
    systems = [s for s in cfg["systems"] if s != "ground_truth"]
    from ..generate_stage import default_robot_library

    if "robot" in systems and not cfg.get("robot_library") and default_robot_library() is None:
        log.warning("no robot gesture library (../shared/realdata/robot_library absent, robot_library unset): "
                    "the robot baseline is left out")
        systems.remove("robot")
    gen = load_generator(cfg["libraries"], cfg["classifier"], cfg["word_selector"],
                         robot_library=cfg.get("robot_library"), encoder=cfg.get("encoder"), device="cpu",
                         config=GeneratorConfig(fps=fps), methods=tuple(systems))
    fgd = FGDModel.load(cfg["fgd_ae"]) if cfg.get("fgd_ae") and Path(cfg["fgd_ae"]).exists() else None
    gt = [corpus.pose(s.id, "3d").positions for s in segs]
    results, samples = {}, {}
    from tqdm import tqdm

    for condition in cfg["conditions"]:
        gen_by_sys = {s: [] for s in systems}
        onsets, gt_onsets, used_gt = [], [], []
        for seg, g in tqdm(list(zip(segs, gt)), desc=f"eval {condition}", unit="clip"):
            if condition == "speech":
                sp = segment_speech(cfg["audio_dir"], seg)
                if sp is None:
                    continue
                audio, sr, words = sp
                speech = gen.speak(audio=audio, sample_rate=sr, words=words)
            else:
                speech = gen.speak(text=seg.text)
            kf, _ = audio_keyframes(speech.audio, speech.sample_rate, fps=fps)
            onsets.append(kf / fps)
            used_gt.append(g)
            for s in systems:
                gen_by_sys[s].append(gen.generate(method=s, seed=int(cfg["seed"]), speech=speech).positions)
            if condition == "speech":
                gt_onsets.append(kf / fps)
        if not used_gt:
            log.warning("condition %s: no clip had speech; skipped", condition)
            continue
        aligned = condition == "speech"
        res = {"ground_truth": system_metrics(used_gt, used_gt, fps, gt_onsets if aligned else None, fgd, False)}
        if aligned:
            res["ground_truth"]["cca"] = 1.0
        for s in systems:
            res[s] = system_metrics(gen_by_sys[s], used_gt, fps, onsets, fgd, aligned)
        results[condition] = res
        samples[condition] = {"ground_truth": used_gt, **gen_by_sys}
    fgd_prov = None
    if fgd is not None:
        st = read_stage(cfg["fgd_ae"])
        fgd_prov = {"path": str(cfg["fgd_ae"]), "sha256": sha256_input(cfg["fgd_ae"]), "git_commit": st["git_commit"],
                    "trained_on": st["inputs"].get("corpus", {}), "config": asdict(fgd.cfg)}
    with artifact_writer(cfg["out"], "eval_motion", inputs={k: cfg.get(k) for k in
                         ("corpus", "libraries", "classifier", "word_selector", "fgd_ae")},
                         config=cfg, overwrite=cfg["overwrite"]) as w:
        w.write_json("metrics.json", {"results": results, "fgd_autoencoder": fgd_prov, "fps": fps,
                                      "segments": [s.id for s in segs]})
        table = report_table(results, fgd_prov)
        plots = write_plots(w, samples, fps)
        w.file("report.md").write_text(table + "\n" + "\n".join(f"![{p}]({p})" for p in plots) + "\n")
        w.counts.update(segments=len(segs))
    print(table)
    print(f"report: {Path(cfg['out']) / 'report.md'}")


COLUMNS = [("acceleration", "accel m/s²", "{:.2f}"), ("jerk", "jerk m/s³", "{:.1f}"),
           ("speed_hellinger", "speed Hellinger ↓", "{:.3f}"), ("fgd", "FGD ↓", "{:.2f}"),
           ("cca", "CCA ↑", "{:.3f}"), ("beat_align", "BeatAlign ↑", "{:.3f}"),
           ("diversity", "diversity m", "{:.3f}"), ("arm_angular_velocity", "arm ang. vel. rad/s", "{:.2f}")]


def report_table(results: dict, fgd_prov) -> str:
    lines = []
    for condition, res in results.items():
        cols = [c for c in COLUMNS if any(c[0] in r for r in res.values())]
        lines += [f"### {'held-out text (TTS speech)' if condition == 'text' else 'held-out clips, their own speech'}",
                  "", "| system | " + " | ".join(c[1] for c in cols) + " |", "|---" * (len(cols) + 1) + "|"]
        for system, r in res.items():
            lines.append(f"| {system} | " + " | ".join(c[2].format(r[c[0]]) if c[0] in r else "–" for c in cols)
                         + " |")
        lines.append("")
    if fgd_prov:
        lines.append(f"FGD autoencoder: {fgd_prov['path']} (sha256 {fgd_prov['sha256'][:12]}, git "
                     f"{fgd_prov['git_commit'][:10]})")
    return "\n".join(lines)


def write_plots(writer, samples: dict, fps: float) -> list[str]:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    out = []
    for condition, by_sys in samples.items():
        fig, axes = plt.subplots(1, 2, figsize=(10, 3.5))
        for system, motions in by_sys.items():
            h = M.speed_histogram(np.concatenate(motions), fps)
            centres = 0.5 * (M.SPEED_BINS[1:] + M.SPEED_BINS[:-1])
            axes[0].plot(centres, h, label=system)
            w = np.concatenate([M.arm_angular_velocity(m, fps) for m in motions]).ravel()
            axes[1].hist(np.clip(w, 0, 15), bins=60, range=(0, 15), density=True, histtype="step", label=system)
        axes[0].set(xlabel="joint speed (m/s)", ylabel="fraction", title="joint speed", yscale="log")
        axes[1].set(xlabel="arm angular velocity (rad/s)", ylabel="density", title="arm angular velocity",
                    yscale="log")
        axes[0].legend()
        fig.suptitle(f"condition: {condition}")
        fig.tight_layout()
        name = f"distributions_{condition}.png"
        fig.savefig(writer.file(name), dpi=100)
        plt.close(fig)
        out.append(name)
    return out
