"""`tgt train fgd-ae` and `tgt eval motion`: GENEA-style numerical comparison of ground truth, ours, random
and robot, on held-out text (TTS speech) and on the held-out clips' own speech."""

from __future__ import annotations

import logging
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np

from library_build.generate_stage import MotionOptions
from library_build.heldout import SEGMENTS_FILE, check_held_out, segment_record
from tgt_dataset.artifacts import artifact_writer, check_can_write, read_stage
from tgt_dataset.corpus import read_corpus
from tgt_dataset.errors import InputError, TgtError
from tgt_dataset.input_guard import read_json, short
from tgt_dataset.params import Common, build_params, narrow
from tgt_dataset.provenance import sha256_input
from tgt_dataset.safe_ids import id_path

from . import bootstrap as B
from .appropriateness import clip_counts, entry_concepts, shares_of
from . import metrics as M
from .external import NpyLayout, SystemFolder, split_system
from .fgd import FGDConfig, FGDModel, train_autoencoder
from training.motion_baselines import BaselineFolders

log = logging.getLogger(__name__)


def corpus_motions(corpus_dir, stream: str = "3d", split: str | None = None, with_ids: bool = False):
    """Every segment's `stream` motion (of one split when given); with_ids: (motions, segment ids)."""
    corpus = read_corpus(corpus_dir)
    out, ids = [], []
    for seg in corpus.segments():
        if (split is None or seg.split == split) and corpus.has_poses(seg.id) and stream in corpus.streams(seg.id):
            out.append(corpus.pose(seg.id, stream).positions)
            ids.append(seg.id)
    if not out:
        raise TgtError(f"{corpus.path}: no segment has a {stream!r} pose stream")
    return (out, ids) if with_ids else out


@dataclass(frozen=True, kw_only=True)
class FGDOptions(FGDConfig, Common):
    """configs/train_fgd_ae.yaml: the autoencoder's FGDConfig (seed: common) and what it learns from."""

    corpus: str
    out: str
    stream: str = "3d"


def train_fgd_ae_command(cfg: dict) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    o = build_params(FGDOptions, cfg, "train fgd-ae")
    check_can_write(o.out, o.overwrite, {"corpus": o.corpus})  # before the training, not after
    split = "train" if _has_split(o.corpus, "train") else None
    motions, ids = corpus_motions(o.corpus, o.stream, split=split, with_ids=True)
    model, losses = train_autoencoder(motions, narrow(FGDConfig, o))
    with artifact_writer(o.out, "train_fgd_ae", inputs={"corpus": o.corpus}, config=cfg,
                         overwrite=o.overwrite) as w:
        model.save(w.path)
        fig, ax = plt.subplots(figsize=(5, 3))
        ax.plot(range(1, len(losses) + 1), losses)
        ax.set(xlabel="epoch", ylabel="reconstruction MSE (z-scored)", yscale="log", title="FGD autoencoder")
        fig.tight_layout()
        fig.savefig(w.file("loss.png"), dpi=100)
        plt.close(fig)
        w.write_json("losses.json", losses)
        w.write_json(SEGMENTS_FILE, segment_record(read_corpus(o.corpus), ids, split or "all"))
        w.counts.update(motions=len(motions), epochs=len(losses))
    print(f"trained the FGD autoencoder on {len(motions)} motions: final loss {losses[-1]:.4f} -> {o.out}")


def _has_split(corpus_dir, split: str) -> bool:
    c = read_corpus(corpus_dir)
    return bool((c.segments_df["split"] == split).any())


def coordinate_name(index: int) -> str:
    """Feature index joint * 3 + axis -> 'l_hip.y'."""
    from tgt_dataset.skeletons import CANONICAL

    return f"{CANONICAL.joint_names[index // 3]}.{'xyz'[index % 3]}"


def segment_speech(audio_dir, seg):
    """The clip's own speech: its video's WAV cut to the clip, words shifted to clip time."""
    import soundfile as sf

    from tgt_dataset.records import WordTiming

    wav = id_path(audio_dir, seg.video, ".wav", where=audio_dir, what="video id")
    if not wav.is_file():
        return None
    info = sf.info(str(wav))
    a, b = int(seg.start * info.samplerate), int(seg.end * info.samplerate)
    audio, sr = sf.read(str(wav), start=a, stop=b, dtype="float32", always_2d=True)
    words = [WordTiming(w.text, max(0.0, w.start - seg.start), max(0.0, w.end - seg.start)) for w in seg.words]
    return audio[:, 0], sr, words


ARM_CHAINS = (("l_shoulder", ("l_elbow", "l_wrist")), ("r_shoulder", ("r_elbow", "r_wrist")))


def on_body(motion: np.ndarray, body: np.ndarray) -> np.ndarray:
    """The motion's arms (elbows and wrists relative to their shoulder) on one fixed body pose (13, 3): what is
    left is the gesture, without the torso posture of whoever or whatever produced it."""
    from tgt_dataset.skeletons import CANONICAL

    m = np.asarray(motion, np.float64)
    out = np.repeat(np.asarray(body, np.float64)[None], len(m), axis=0)
    for sh, joints in ARM_CHAINS:
        s = CANONICAL.index(sh)
        for j in joints:
            k = CANONICAL.index(j)
            out[:, k] = body[s] + (m[:, k] - m[:, s])
    return out


def system_metrics(motions: list[np.ndarray], gt: list[np.ndarray], fps: float, onsets: list[np.ndarray] | None,
                   fgd: FGDModel | None, aligned: bool, body: np.ndarray | None = None) -> dict:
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
        if body is not None:  # every system's arms on the held-out truth's median body (gt untouched)
            out["fgd_arms"] = fgd.fgd(gt, [on_body(m, body) for m in motions])
    return out


MAIN_MEASURES = ("acceleration", "jerk", "speed_hellinger", "fgd")
GENERATED = ("ours", "ours_paper", "random", "robot")
BASELINES = ("yoon2019", "gesticulator")  # the paper's comparison systems (training/motion_baselines.py)
SYSTEMS = ("ground_truth", "noise_floor") + GENERATED + BASELINES


@dataclass(frozen=True, kw_only=True)
class EvalMotionOptions(MotionOptions):
    """configs/eval_motion.yaml: the systems compared, and the generator's inputs and settings for `ours`."""

    corpus: str
    audio_dir: str
    fgd_ae: str | None = "packaged"  # evaluation/fgd_extractor.py: packaged | <folder> | None (no FGD)
    fgd_seeds: str | None = "packaged"  # the ranking check's extra extractors: packaged | <folder> | None
    out: str
    split: str | None = "all"
    max_segments: int | None = 0
    systems: tuple[str, ...] = ("ground_truth", "noise_floor", "ours", "ours_paper", "random", "robot")
    seeds: tuple[int, ...] | None = None
    bootstrap: int = 1000
    noise_floor_corpus: str | None = None
    conditions: tuple[str, ...] = ("text", "speech")
    npy: NpyLayout = NpyLayout()  # what other systems' .npy files hold (evaluation/external.py)
    bvh_unit: str = "auto"  # other systems' BVH unit (auto | m | cm | mm | inch | cmu), as ingest's
    baselines: BaselineFolders = BaselineFolders()  # yoon2019 / gesticulator: `tgt train baseline` folders


def eval_segments(corpus, split: str, max_segments: int) -> list:
    """The evaluated segments: those of `split` ("all": every one) with a 3D stream, the first max_segments."""
    segs = [s for s in corpus.segments() if (split == "all" or s.split == split) and corpus.has_poses(s.id)
            and "3d" in corpus.streams(s.id)]
    if not segs:
        raise TgtError(f"{corpus.path}: no {split!r} segment with 3D motion to evaluate on")
    return segs[: int(max_segments)] if max_segments and int(max_segments) > 0 else segs


def noise_floor_motions(o: EvalMotionOptions, n: int, seed: int, evaluated_keys: set[str], fgd_dir=None,
                        fps: float | None = None) -> tuple[list[np.ndarray], str]:
    """Training truth for the noise-floor row: n clips (seeded) of `noise_floor_corpus` (default: the corpus the
    FGD autoencoder was trained on, its training segments), none of them an evaluated segment."""
    from library_build.heldout import corpus_keys

    path, ids = o.noise_floor_corpus, None
    if not path and fgd_dir and (Path(fgd_dir) / SEGMENTS_FILE).is_file():
        f = Path(fgd_dir) / SEGMENTS_FILE
        rec = read_json(f, what=f"a segment record ({SEGMENTS_FILE})")
        try:
            path, ids = str(rec["corpus"]), list(rec["segments"])
        except (KeyError, TypeError) as e:
            raise InputError(f, f"not a segment record: {type(e).__name__} {short(e)}") from None
    if not path or not Path(path).exists():
        return [], ""
    c = read_corpus(path)
    if ids is None:
        split = "train" if (c.segments_df["split"] == "train").any() else "all"
        ids = [s.id for s in c.segments() if split == "all" or s.split == split]
    keys = corpus_keys(c, ids)
    ids = sorted(i for k, i in keys.items() if k not in evaluated_keys)
    ids = [i for i in ids if c.has_poses(i) and "3d" in c.streams(i)]
    if not ids:
        return [], ""
    pick = np.random.default_rng(seed).choice(len(ids), size=min(n, len(ids)), replace=False)
    return [at_rate(c.pose(ids[int(i)], "3d"), fps) for i in sorted(pick)], str(c.path)


def at_rate(seq, fps: float | None) -> np.ndarray:
    """A pose stream's positions at `fps` (a corpus at another rate, e.g. BVH at 120 fps, is resampled)."""
    from tgt_dataset.timeseries import resample_rate

    if fps is None or abs(float(seq.fps) - fps) < 1e-6:
        return seq.positions
    return resample_rate(np.asarray(seq.positions, np.float64), float(seq.fps), fps)


def eval_motion_command(cfg: dict) -> None:
    from library_build.generate import GeneratorConfig
    from library_build.generate_stage import config_from, default_robot_library, load_generator
    from library_build.heldout import check_held_out, corpus_keys
    from tgt_dataset.speech.keyframes import audio_keyframes

    from . import fgd_extractor

    o = build_params(EvalMotionOptions, cfg, "eval motion")
    if o.bootstrap < 0:
        raise TgtError(f"eval motion: bootstrap={o.bootstrap}; expected 0 (no intervals) or a number of draws")
    fgd_dir, fgd_kind = fgd_extractor.resolve(o.fgd_ae)
    seed_dirs = fgd_extractor.resolve_seeds(o.fgd_seeds) if fgd_dir is not None else []  # refused before any work
    if fgd_dir is None and o.fgd_seeds not in (None, "", "null", "none"):
        log.info("eval motion: fgd_ae=null computes no FGD, so fgd_seeds=%s ranks nothing", o.fgd_seeds)
    builtin, external = [], []
    for v in o.systems:
        name, folder = split_system(v)
        if folder is not None:
            if name in SYSTEMS or name in [e[0] for e in external]:
                raise TgtError(f"eval motion: system name {name!r} is taken; name the folder otherwise "
                               "(<name>:<folder>)")
            external.append((name, folder))
        else:
            builtin.append(name)
    unknown = set(builtin) - set(SYSTEMS)
    if unknown:
        raise TgtError(f"eval motion: unknown system(s) {', '.join(sorted(unknown))}; expected {', '.join(SYSTEMS)} "
                       "or <name>:<folder of BVH, .npy or `tgt generate` outputs>")
    systems = [s for s in builtin if s in GENERATED]
    inputs = {k: getattr(o, k) for k in ("corpus", "libraries", "classifier", "word_selector")}
    if not systems:  # no generator: its inputs are not read
        inputs = {"corpus": o.corpus}
    inputs["fgd_ae"] = fgd_dir
    baselines = [s for s in builtin if s in BASELINES]
    from training.motion_baselines import folder_of, load_systems, motion_at

    inputs.update({f"baseline:{b}": folder_of(o.baselines, b, o.work) for b in baselines})
    inputs.update({f"system:{n}": f for n, f in external})
    check_can_write(o.out, o.overwrite, {**inputs, "audio_dir": o.audio_dir, "robot_library": o.robot_library,
                                         "noise_floor_corpus": o.noise_floor_corpus})  # before the generation
    folders = [SystemFolder(n, f, o.npy, o.bvh_unit) for n, f in external]  # a missing or empty folder: refused now
    models = load_systems(baselines, o.baselines, o.work)  # a missing or bad model folder: one line, now
    fps = o.fps
    corpus = read_corpus(o.corpus)
    split = o.split or "test"
    segs = eval_segments(corpus, split, o.max_segments or 0)
    # nothing evaluated may have been seen by a model or a library (their provenance says what they saw)
    held_out = check_held_out(corpus, [s.id for s in segs], {
        "libraries": ("libraries", o.libraries if systems else None),
        "classifier": ("classifier", o.classifier if set(systems) & {"ours", "ours_paper"} else None),
        "word_selector": ("word_selector", o.word_selector if set(systems) & {"ours", "ours_paper"} else None),
        "fgd_autoencoder": ("fgd_ae", fgd_dir),
        **{f"{b}_model": ("baseline", folder_of(o.baselines, b, o.work)) for b in baselines}})
    if "robot" in systems and not o.robot_library and default_robot_library() is None:
        log.warning("no robot gesture library (../shared/realdata/robot_library absent, robot_library unset): "
                    "the robot baseline is left out")
        systems.remove("robot")
    base = config_from(o)
    configs = {"ours": base, "random": base, "robot": base,
               "ours_paper": GeneratorConfig.preset_config("paper", fps=fps)}
    gen = None
    if systems:
        methods = tuple({"ours_paper": "ours"}.get(s, s) for s in systems)
        gen = load_generator(o.libraries, o.classifier, o.word_selector,
                             robot_library=o.robot_library, encoder=o.encoder, device="cpu",
                             config=base, methods=methods)
    fgd = FGDModel.load(fgd_dir) if fgd_dir is not None else None
    gt = [at_rate(corpus.pose(s.id, "3d"), fps) for s in segs]
    seeds = list(o.seeds or [o.seed])
    floor, floor_from = ([], "")
    if "noise_floor" in builtin:
        floor, floor_from = noise_floor_motions(o, len(segs), o.seed,
                                                set(corpus_keys(corpus, [s.id for s in segs])), fgd_dir, fps)
        if not floor:
            log.warning("no training truth found for the noise-floor row (set noise_floor_corpus=<corpus>)")
    results, spread, samples, results_ci, comparisons, type_shares, rankings = {}, {}, {}, {}, [], {}, {}
    seed_models = [(f"{d.name} ({fgd_extractor.extractor_sha256(d)[:12]})", FGDModel.load(d)) for d in seed_dirs]
    fgd_name = (f"{fgd_kind} ({fgd_extractor.extractor_sha256(fgd_dir)[:12]})" if fgd_dir is not None else "")
    gestures_of: dict = {}
    for g_ in corpus.gestures():
        gestures_of.setdefault(g_.segment, []).append(g_)
    concepts = entry_concepts(o.libraries) if systems and o.libraries and Path(o.libraries).exists() else {}
    from tqdm import tqdm

    for condition in o.conditions:
        if condition == "text" and not systems and not models:
            if folders:
                log.info("condition text skipped: no generated system (other systems are scored on the clips' "
                         "own speech)")
            continue
        per_seed = {s: {seed: [] for seed in seeds} for s in systems}
        plans = {s: [] for s in systems}  # (plan, words) of the first seed, for the appropriateness measures
        others = ({f.name: [] for f in folders} if condition == "speech" else {}) | {b: [] for b in models}
        onsets, gt_onsets, used_gt, used_segs = [], [], [], []
        for seg, g in tqdm(list(zip(segs, gt)), desc=f"eval {condition}", unit="clip"):
            kf = np.zeros(0)
            speech = None
            if condition == "speech":
                sp = segment_speech(o.audio_dir, seg)
                if sp is None and (systems or models):
                    continue
                if sp is not None:
                    audio, sr, words = sp
                    if gen is not None:
                        speech = gen.speak(audio=audio, sample_rate=sr, words=words)
                    else:
                        kf, _ = audio_keyframes(audio, sr, fps=fps)
            elif gen is not None:
                speech = gen.speak(text=seg.text)
            else:  # only baselines: the held-out text through the TTS
                from tgt_dataset.speech.tts import get_tts

                speech = get_tts("espeak").synthesize(seg.text)
            if speech is not None:
                kf, _ = audio_keyframes(speech.audio, speech.sample_rate, fps=fps)
            onsets.append(kf / fps)
            used_gt.append(g)
            used_segs.append(seg)
            analysis = gen.analyse(speech) if speech is not None and {"ours", "ours_paper"} & set(systems) else None
            for s in systems:
                method = {"ours_paper": "ours"}.get(s, s)
                for seed in seeds:
                    mo = gen.generate(method=method, seed=seed, speech=speech, config=configs[s], analysis=analysis)
                    per_seed[s][seed].append(mo.positions)
                    if seed == seeds[0]:
                        plans[s].append((mo.plan, len(mo.speech.words)))
            for f in folders if condition == "speech" else ():
                others[f.name].append(f.motion(seg.id, fps, len(g), video=seg.video, start=float(seg.start)))
            for b, model in models.items():  # on the speech the generator got (without one: the clip's own)
                said = (speech.audio, speech.sample_rate, speech.words, speech.duration) if speech is not None \
                    else (audio, sr, words, len(audio) / sr)
                others[b].append(motion_at(model, fps, *said))
            if condition == "speech":
                gt_onsets.append(kf / fps)
        if not used_gt:
            log.warning("condition %s: no clip had speech (audio_dir=%s); skipped", condition, o.audio_dir)
            continue
        aligned = condition == "speech"
        body = np.nanmedian(np.concatenate(used_gt), axis=0)
        res = {"ground_truth": system_metrics(used_gt, used_gt, fps, gt_onsets if aligned else None, fgd, False,
                                              body)}
        sd = {"ground_truth": {k: 0.0 for k in res["ground_truth"]}}
        if aligned:
            res["ground_truth"]["cca"] = 1.0
        if floor:
            res["noise_floor"] = system_metrics(floor, used_gt, fps, None, fgd, False, body)
            sd["noise_floor"] = {k: 0.0 for k in res["noise_floor"]}
        for s in systems:
            runs = [system_metrics(per_seed[s][seed], used_gt, fps, onsets, fgd, aligned, body) for seed in seeds]
            res[s] = {k: float(np.mean([r[k] for r in runs])) for k in runs[0]}
            sd[s] = {k: float(np.std([r[k] for r in runs])) for k in runs[0]}
        for name, motions in others.items():
            res[name] = system_metrics(motions, used_gt, fps, onsets, fgd, aligned, body)
            sd[name] = {k: 0.0 for k in res[name]}
        counts = {s: clip_counts(used_segs, plans[s], gestures_of, aligned, fps, concepts,
                                 [len(m) for m in per_seed[s][seeds[0]]]) for s in systems}
        ci, comp = intervals(used_gt, {s: per_seed[s][seeds[0]] for s in systems} | others, floor, fps, fgd,
                             o.bootstrap, o.seed, [(a, b) for a in ("ours", "ours_paper")
                                                   for b in ("random", "robot", *others)], counts)
        for s, point in ci["point"].items():
            for k in ("fgd_g", "fgd_k", *APPROPRIATENESS):
                if k in point and (s != "ground_truth" or k in ("fgd_g", "fgd_k")):
                    res.setdefault(s, {})[k] = point[k]
        type_shares[condition] = {s: shares_of(c["type_f1_words"].sum(0)) for s, c in counts.items()
                                  if "type_f1_words" in c}
        if fgd is not None and seed_models:
            rankings[condition] = fgd_rankings(used_gt, {s: per_seed[s][seeds[0]] for s in systems} | others
                                               | ({"noise_floor": floor} if floor else {}),
                                               [(fgd_name, fgd)] + seed_models)
        results_ci[condition] = ci["ci95"]
        comparisons += [{"condition": condition, **c} for c in comp]
        results[condition], spread[condition] = res, sd
        samples[condition] = {"ground_truth": used_gt, **({"noise_floor": floor} if floor else {}),
                              **{s: per_seed[s][seeds[0]] for s in systems}, **others}
    if not results:
        raise TgtError(f"eval motion: nothing was evaluated (conditions {list(o.conditions)}; no clip had speech in "
                       f"{o.audio_dir}, or no system to score in that condition)")
    fgd_prov = fgd_extractor.provenance(fgd_dir, fgd_kind, fgd) if fgd is not None else None
    with artifact_writer(o.out, "eval_motion", inputs=inputs, config=cfg, overwrite=o.overwrite) as w:
        w.write_json("metrics.json", {
            "results": results, "results_sd": spread, "seeds": seeds, "fps": fps,
            "results_ci95": results_ci, "comparisons": comparisons, "type_shares": type_shares,
            "fgd_rankings": rankings,
            "bootstrap": {"draws": o.bootstrap, "seed": o.seed, "raw_frames": B.RAW_FRAMES,
                          "note": "paired over clips (one draw serves every system and the truth); generated systems "
                                  f"with their first generation seed ({seeds[0]}); FGD_g / FGD_k on "
                                  f"{B.RAW_FRAMES} frames drawn with replacement"},
            "fgd_extractor": ({"kind": fgd_kind, "sha256": fgd_prov["sha256"], "path": fgd_prov["path"]}
                              if fgd_prov else {"kind": None, "sha256": None, "path": None}),
            "fgd_autoencoder": fgd_prov,
            "split": split, "segments": [s.id for s in segs], "noise_floor_from": floor_from,
            "other_systems": {f.name: f.record() for f in folders},
            "baselines": {b: folder_of(o.baselines, b, o.work) for b in models},
            "held_out": {"checked": held_out, "evaluated_segments": len(segs),
                         "note": "no evaluated segment is in any model's or library's provenance"},
            "presets": {"ours": asdict(base), "ours_paper": asdict(configs["ours_paper"])}})
        table = report_table(results, fgd_prov, spread if len(seeds) > 1 else None)
        for condition, by_sys in type_shares.items():
            for name, sh in by_sys.items():
                table += (f"\n\ntype shares of the words ({condition}, {name}): shown "
                          + " ".join(f"{k} {v:.2f}" for k, v in sh["shown"].items()) + "; truth "
                          + " ".join(f"{k} {v:.2f}" for k, v in sh["truth"].items()))
        if rankings:
            table += "\n\n" + rankings_text(rankings)
        elif fgd is not None:
            table += "\n\nFGD ranking check: no other extractor seeds (fgd_seeds) in this install"
        if comparisons:
            table += "\n\n" + comparisons_table(comparisons, o.bootstrap)
        plots = write_plots(w, samples, fps)
        w.file("report.md").write_text(table + "\n" + "\n".join(f"![{p}]({p})" for p in plots) + "\n")
        w.counts.update(segments=len(segs))
    print(table)
    print(f"report: {Path(o.out) / 'report.md'}")


COLUMNS = [("acceleration", "accel m/s²", "{:.2f}"), ("jerk", "jerk m/s³", "{:.1f}"),
           ("speed_hellinger", "speed Hellinger ↓", "{:.3f}"), ("fgd", "FGD ↓", "{:.1f}"),
           ("fgd_arms", "FGD arms on one body ↓", "{:.1f}"), ("fgd_g", "FGD_g poses ↓", "{:.3f}"),
           ("fgd_k", "FGD_k velocities ↓", "{:.2f}")]
# appropriateness (evaluation/appropriateness.py), higher is better
APPROPRIATENESS = ("type_f1_words", "type_f1", "type_f1_mismatched", "type_f1_gap", "concept_accuracy")
FIT_COLUMNS = [("type_f1_words", "type F1 words ↑", "{:.3f}"), ("type_f1", "type F1 frames ↑", "{:.3f}"),
               ("type_f1_mismatched", "… mismatched speech", "{:.3f}"),
               ("type_f1_gap", "own − mismatched ↑", "{:+.3f}"),
               ("concept_accuracy", "concept accuracy ↑", "{:.3f}")]


def intervals(gt: list[np.ndarray], systems: dict[str, list[np.ndarray]], floor: list[np.ndarray], fps: float,
              fgd: FGDModel | None, n_boot: int, seed: int, pairs,
              counts: dict[str, dict] | None = None) -> tuple[dict, list[dict]]:
    """The paired bootstrap of evaluation/bootstrap.py over the evaluated clips ({"point", "ci95"}, comparisons);
    the noise floor (other clips, not paired) gets its FGD_g / FGD_k point values only."""
    from .fgd import missing_features

    everything = list(gt) + [m for ms in systems.values() for m in ms] + list(floor)
    keep = B.finite_columns(everything)
    missing = sorted(set().union(*(missing_features(m) for m in everything))) if fgd is not None else []

    def stats(motions, name=None):
        feats = None
        if fgd is not None:  # a clip shorter than the FGD window has no features of its own
            feats = [fgd.features([m], missing) if len(m) >= fgd.cfg.window else None for m in motions]
            dim = next((f.shape[1] for f in feats if f is not None), 0)
            feats = [f if f is not None else np.zeros((0, dim), np.float32) for f in feats]
        return B.clip_stats(motions, fps, feats, keep, (counts or {}).get(name))

    truth = stats(gt)
    all_stats = {"ground_truth": truth, **{s: stats(ms, s) for s, ms in systems.items() if len(ms) == len(gt)}}
    ci, comp = B.bootstrap(all_stats, truth, n_boot, seed, pairs)
    if floor:
        f = B.clip_stats(floor, fps, None, keep)
        rng = np.random.default_rng(seed)
        idx_t, idx_f = np.arange(len(gt)), np.arange(len(floor))
        ci["point"]["noise_floor"] = {
            k: B.frechet(B.frames(getattr(truth, part), idx_t, B.RAW_FRAMES, rng),
                       B.frames(getattr(f, part), idx_f, B.RAW_FRAMES, rng))
            for k, part in (("fgd_g", "poses"), ("fgd_k", "velocities"))}
    return ci, comp


def fgd_rankings(gt: list[np.ndarray], systems: dict[str, list[np.ndarray]], models) -> dict:
    """Each extractor's FGD of every system and the order it puts them in (lowest first); whether all agree."""
    per = []
    for name, model in models:
        values = {s: float(model.fgd(gt, ms)) for s, ms in systems.items() if len(ms)}
        per.append({"extractor": name, "fgd": values, "ranking": sorted(values, key=values.get)})
    orders = {tuple(p["ranking"]) for p in per}
    systems_only = {tuple(x for x in p["ranking"] if x != "noise_floor") for p in per}
    out = {"extractors": per, "same_order": len(orders) == 1, "same_order_of_systems": len(systems_only) == 1}
    if "ours" in systems and "random" in systems:
        out["ours_below_random"] = sum(p["fgd"]["ours"] < p["fgd"]["random"] for p in per)
    return out


def rankings_text(rankings: dict) -> str:
    lines = ["### FGD ranking under each extractor seed (lowest FGD first)", ""]
    for condition, r in rankings.items():
        for p in r["extractors"]:
            lines.append(f"- {condition}, {p['extractor']}: " + " < ".join(
                f"{s} {p['fgd'][s]:.1f}" for s in p["ranking"]))
        tail = (f"; ours below random under {r['ours_below_random']} of {len(r['extractors'])}"
                if "ours_below_random" in r else "")
        lines.append(f"- {condition}: the same order under all {len(r['extractors'])} extractors: "
                     f"{'yes' if r['same_order'] else 'no'} (the systems without the noise floor: "
                     f"{'yes' if r.get('same_order_of_systems') else 'no'}){tail}")
    return "\n".join(lines)


def comparisons_table(comparisons: list[dict], draws: int) -> str:
    """Markdown: each difference a - b with its 95 % interval and which side wins (lower is better)."""
    lines = [f"### Differences with 95 % intervals ({draws} paired bootstrap draws over clips; FGD, speed, "
             "accel / jerk errors: lower is better; type F1, concept accuracy: higher)", "",
             "| condition | a − b | measure | diff | 95 % interval | better |", "|---|---|---|---|---|---|"]
    for c in comparisons:
        lines.append(f"| {c['condition']} | {c['a']} − {c['b']} | {c['measure']} | {c['diff']:+.3f} | "
                     f"[{c['ci95'][0]:+.3f}, {c['ci95'][1]:+.3f}] | {c['better']} |")
    return "\n".join(lines)
# Reported, but they do not separate systems on this data (docs/evaluation.md): diagnostics only
DIAGNOSTICS = [("cca", "CCA (diag.)", "{:.3f}"), ("beat_align", "BeatAlign (diag.)", "{:.3f}"),
               ("diversity", "diversity m", "{:.3f}"), ("arm_angular_velocity", "arm ang. vel. rad/s", "{:.2f}")]


def report_table(results: dict, fgd_prov, spread: dict | None = None) -> str:
    """Markdown: per condition, the main measures (mean ± sd over generation seeds when given) with the
    accel / jerk ratio to the truth, then the diagnostics."""
    lines = []
    for condition, res in results.items():
        gt = res.get("ground_truth", {})
        lines += [f"### {'held-out text (TTS speech)' if condition == 'text' else 'held-out clips, their own speech'}",
                  ""]
        for title, columns in (("", COLUMNS), ("appropriateness: does the gesture fit what is said", FIT_COLUMNS),
                               ("diagnostics (they do not separate systems here)", DIAGNOSTICS)):
            cols = [c for c in columns if any(c[0] in r for r in res.values())]
            if not cols:
                continue
            if title:
                lines += [f"*{title}*", ""]
            extra = ["accel / truth", "jerk / truth"] if columns is COLUMNS else []
            lines += ["| system | " + " | ".join([c[1] for c in cols] + extra) + " |",
                      "|---" * (len(cols) + len(extra) + 1) + "|"]
            for system, r in res.items():
                cells = []
                for key, _, fmt in cols:
                    if key not in r:
                        cells.append("–")
                        continue
                    sd = (spread or {}).get(condition, {}).get(system, {}).get(key)
                    cells.append(fmt.format(r[key]) + (f" ± {fmt.format(sd)}" if sd else ""))
                if extra:
                    cells += [f"{r[k] / gt[k]:.2f}×" if gt.get(k) else "–" for k in ("acceleration", "jerk")]
                lines.append(f"| {system} | " + " | ".join(cells) + " |")
            lines.append("")
    if fgd_prov:
        lines.append(f"FGD extractor: {fgd_prov.get('extractor', 'workspace')}, {fgd_prov['path']} (sha256 "
                     f"{fgd_prov['sha256'][:12]}, git {(fgd_prov.get('git_commit') or '?')[:10]})")
        if fgd_prov.get("constant_coordinates_left_out"):
            lines.append("FGD leaves out the coordinates that do not move in its training motion: "
                         + ", ".join(fgd_prov["constant_coordinates_left_out"]))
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
