"""`tgt demo work=W`: the whole pipeline on the embedded synthetic corpus, each step exactly the `tgt` command
a user would type (same configs, same workspace defaults), so every later command with `work=W` just works.

synth -> ingest -> train lifter -> lift -> annotate import -> annotate aggregate -> (text corpus: synth ->
annotate import -> annotate aggregate) -> train classifier -> train word-selector -> build-libraries -> generate
-> train fgd-ae -> train baseline (yoon2019, gesticulator) -> eval motion -> study export -> study simulate ->
study import -> study analyze (simulated raters) -> (the held-out talks as BEAT takes: export beat -> ingest
source=beat -> eval classifier) -> release"""

from __future__ import annotations

import logging
import time
from dataclasses import dataclass
from pathlib import Path

from .errors import TgtError
from .params import Common, build_params
from .workspace import work_dir, work_path

log = logging.getLogger(__name__)


@dataclass(frozen=True, kw_only=True)
class DemoOptions(Common):
    """configs/demo.yaml."""

    preset: str = "default"  # default | paper (every stage's preset=paper) | tiny (the same as size=tiny)
    size: str = "default"  # default | tiny (tests: tiny models, few epochs)
    talks: int = 8
    clips_per_talk: int = 6
    eval_segments: int = 12
    heldout_talks: int = 3
    lifter_epochs: int = 6
    lifter_talks: int = 8
    text_talks: int = 150  # 0: the text models learn from the demo's own annotated talks
    release_version: str = "0.1.0"
    sentences: tuple[str, ...] = ("The economy will grow into a big circle of trade around the world",
                                  "I really think that we should push this idea forward together",
                                  "So let me show you how small the box was and how it exploded")


DEMO_PRESETS = ("default", "paper", "tiny")
EVAL_SYSTEMS = ("ground_truth", "noise_floor", "ours", "ours_paper", "random", "robot", "yoon2019", "gesticulator")
STUDY_SYSTEMS = ("ground_truth", "ours", "random", "yoon2019", "gesticulator")
# the simulated raters' true mean ratings (0-100): a stated truth in the paper's order, to exercise the analysis
STUDY_TRUTH = "truth={ground_truth: 70, ours: 58, gesticulator: 50, yoon2019: 47, random: 44}"


def demo_steps(o: DemoOptions) -> list[tuple[str, list[str]]]:
    """(command, overrides) for every step; size=tiny (or preset=tiny) shrinks the training steps for tests;
    preset=paper passes preset=paper to every stage that has one (docs/reproducing.md)."""
    from .cli import as_typed  # demo sentences are free text, as a person would type them
    if o.text_talks < 0:  # refused before any step runs, not after minutes of them
        raise TgtError(f"demo: text_talks must be 0 (the text models learn from the demo's own talks) or a number "
                       f"of talks, got {o.text_talks}")
    if o.preset not in DEMO_PRESETS or o.size not in ("default", "tiny"):
        raise TgtError(f"demo: preset must be one of {', '.join(DEMO_PRESETS)} and size default or tiny, got "
                       f"preset={o.preset} size={o.size}")
    work = str(Path(o.work).resolve())
    tiny = o.preset == "tiny" or o.size == "tiny"
    paper = ["preset=paper"] if o.preset == "paper" else []  # each stage the paper fixes runs its preset=paper
    common = [f"work={work}", f"seed={o.seed}", f"workers={o.workers}", f"device={o.device}"]
    if o.overwrite:
        common.append("overwrite=true")
    # the default (temporal) lifter, trained briefly (batch 32: half the cost of 64 for the same quality on a
    # tuning corpus, docs/decisions/temporal-lifter.md) on one thread (several times faster than torch's default
    # when the cores are shared): the demo must finish in minutes on 2 cores
    lifter = (["max_epochs=2", "steps_per_epoch=50", "hidden=128", "val_poses=500", "stat_poses=2000",
               "temporal.channels=32"] if tiny
              else [f"max_epochs={o.lifter_epochs}", "steps_per_epoch=150"] + ([] if paper else ["batch_size=32"])
              ) + ["threads=1"] + paper  # the paper's lifter: Martinez et al.'s batch of 64
    text = ["encoder=tiny", "epochs=2"] if tiny else []
    # the paper's study needs 30 held-out clips with speech (6 per talk: 6 talks leave a choice near 10 s)
    heldout_talks = max(o.heldout_talks, 6) if paper and not tiny else o.heldout_talks
    synth, lifter_synth, heldout = (work_dir(work, k) for k in ("synth", "lifter_synth", "heldout"))
    steps = [
        ("synth", [f"talks={o.talks}", f"clips_per_talk={o.clips_per_talk}"]),
        ("ingest", ["source=synth", f"input={synth}"]),
        # the lifter learns from a separate synthetic corpus (another seed: other speakers and talks), never
        # from the true 3D of the talks it lifts; `lift` then scores its 3D against that truth
        ("synth", [f"talks={o.talks if tiny else o.lifter_talks}", f"clips_per_talk={o.clips_per_talk}",
                   f"out={lifter_synth}", f"seed={o.seed + 2000}"]),
        ("train lifter", [f"data=[{lifter_synth}/corpus]"] + lifter),
        ("lift", [f"truth={synth}/corpus"] + paper),
        ("annotate import", []),
        ("annotate aggregate", []),
    ]
    text_talks = min(o.text_talks, o.talks) if tiny else o.text_talks
    if text_talks:
        # the text models learn from a larger crowd-labelled corpus of other talks and speakers (seed + 3000):
        # the demo's 8 lifted talks give 36 training texts, too few for either model (docs/training.md). The same
        # import and aggregation as above, without 2D or lifting: only the words and their labels are used
        text_synth, text_ann, text_annotated = (work_dir(work, k) for k in
                                                ("text_synth", "text_annotations", "text_annotated"))
        steps += [
            # spoken register: metaphoric / deictic gestures on ordinary words and disfluencies, so the models
            # meet talks as aligners transcribe them (docs/training.md, "Real speech")
            ("synth", [f"talks={text_talks}", f"clips_per_talk={o.clips_per_talk}", f"out={text_synth}",
                       f"seed={o.seed + 3000}", "register=spoken"]),
            ("annotate import", [f"results={text_synth}/mturk/batch_results.csv", f"out={text_ann}"]),
            ("annotate aggregate", [f"annotations={text_ann}", f"corpus={text_synth}/corpus",
                                    f"out={text_annotated}"]),
        ]
        text = text + [f"corpus={text_annotated}"]
    steps += [
        ("train classifier", text + paper),
        ("train word-selector", text + paper),
        ("build-libraries", (["encoder=tiny"] if tiny else []) + paper),
    ]
    for i, sentence in enumerate(o.sentences):
        steps.append(("generate", [as_typed(f"text={sentence}"), f"out={work_dir(work, 'generated')}/demo_{i}"]
                      + (["video=false"] if tiny else []) + paper))
    steps += [
        # FGD features learnt from the motion the systems are compared with (the true 3D here)
        ("train fgd-ae", [f"corpus={synth}/corpus"] + (["epochs=3"] if tiny else [])),
        # evaluated on talks no model or library has seen: a second synthetic corpus of another seed, its true
        # 3D the ground truth (eval motion refuses any model or library whose provenance holds one of them)
        ("synth", [f"talks={heldout_talks}", f"clips_per_talk={o.clips_per_talk}",
                   f"out={heldout}", f"seed={o.seed + 1000}"]),
        # FGD from the packaged extractor (the same in every workspace); the noise floor's training truth is the
        # demo corpus's true 3D (the packaged extractor's own training corpus is not shipped)
        # the paper's comparison systems, trained on the demo's lifted corpus and speech (docs/baselines.md;
        # their full 100 / 50 epochs take ~10 min on 2 cores; the demo gives them 8, so they are undertrained)
        ("train baseline", ["name=yoon2019"] + (["epochs=2", "encoder=tiny"] if tiny else ["epochs=8"])),
        ("train baseline", ["name=gesticulator"] + (["epochs=2", "encoder=tiny"] if tiny else ["epochs=8"])),
        ("eval motion", [f"corpus={heldout}/corpus", f"audio_dir={heldout}/audio", "split=all",
                         f"max_segments={o.eval_segments}", f"noise_floor_corpus={synth}/corpus",
                         f"systems=[{','.join(EVAL_SYSTEMS)}]"] + paper),
        # a rating study of the paper's systems on held-out talks (docs/study.md), answered by SIMULATED raters
        # whose true means are stated (the paper's order, Fig. 5): it shows the chain and the paper's analysis
        # (repeated-measures ANOVA + Tukey HSD beside Wilcoxon / Holm), not how people would rate these systems
        # (preset=paper at full size: the paper's 30 clips of about 10 s, human-likeness muted; otherwise 4 clips)
        ("study export", [f"corpus={heldout}/corpus", f"audio_dir={heldout}/audio",
                          f"systems=[{','.join(STUDY_SYSTEMS)}]", "sessions=4", f"size={48 if tiny else 96}"]
         + ([] if paper and not tiny else ["segments=4"]) + paper),
        ("study simulate", [STUDY_TRUTH, "raters=24"]),
        ("study import", []),
        ("study analyze", paper),
        # the same held-out talks as a dataset that ships its own labels (BEAT's take layout): exported, ingested
        # with source=beat (labels from the semantic-label files, no crowd), and the text models scored on them
        ("export beat", [f"corpus={heldout}/corpus"]),
        ("ingest", ["source=beat", f"input={work_dir(work, 'beat_export')}", f"out={work_dir(work, 'beat_corpus')}"]),
        ("eval classifier", [f"corpus={work_dir(work, 'beat_corpus')}", "ablation=false",
                             f"out={work_dir(work, 'eval')}/classifier_beat"]),
        ("release", [f"version={o.release_version}"]),
    ]
    out = []
    for name, extra in steps:  # a step's own seed= replaces the common one
        own = {x.split("=", 1)[0] for x in extra}
        out.append((name, [x for x in common if x.split("=", 1)[0] not in own] + extra))
    return out


def demo_command(cfg: dict) -> None:
    from .cli import COMMANDS, compose_config, handler_of

    o = build_params(DemoOptions, cfg, "demo")
    work = Path(o.work)
    if not o.overwrite and work.is_dir() and any(work.iterdir()):
        raise TgtError(f"workspace {work} is not empty (a previous demo?); pass work=<new dir>, or "
                       "overwrite=true to rebuild every artifact in it")
    steps = demo_steps(o)
    t_all = time.perf_counter()
    timings = []
    for name, overrides in steps:
        if name == "release" and (work_path(work, "releases") / o.release_version).exists():
            print(f"\n== tgt release: {o.release_version} exists and releases are immutable: skipped "
                  "(release_version=<new> makes another)")
            continue
        print(f"\n== tgt {name} " + " ".join(x for x in overrides if not x.startswith(("work=", "seed=", "workers=", "device="))))
        sub = compose_config(COMMANDS[name][1], overrides)
        t0 = time.perf_counter()
        handler_of(name)(sub)
        timings.append((name, time.perf_counter() - t0))
    if (work_path(work, "lifted") / "report.parquet").is_file():
        from .lifting.stage import print_truth_summary
        print_truth_summary(work_path(work, "lifted"))
    print("\n== demo finished in {:.0f} s".format(time.perf_counter() - t_all))
    for name, dt in timings:
        print(f"   {name:<22} {dt:7.1f} s")
    print(f"\nWhere to look (workspace {work}):")
    lifted = work_path(work, "lifted")
    for path, what in ((work_path(work, "synth"), "synthetic corpus: OpenPose JSON, audio, words, MTurk CSV, pickles, "
                                                  "ground truth"),
                       (lifted, f"ingested and lifted corpus (tgt validate work/{lifted.name})"),
                       (work_path(work, "annotated"), "the TED Gesture-Type dataset: 3D + consensus gestures"),
                       (work_path(work, "text_annotated"), "the text models' crowd-labelled corpus (other talks)"),
                       (work_path(work, "lifter").parent, "lifter, classifier, word selector, FGD autoencoder"),
                       (work_path(work, "libraries"), "imagistic, beat and no-gesture libraries (tgt qa library)"),
                       (work_path(work, "generated"), "generated gestures: motion.mp4, motion.rrd (rerun), BVH, "
                                                      "Kinect CSV, scores"),
                       (work_path(work, "eval") / "report.md", "numerical evaluation"),
                       (work_path(work, "study") / "analysis" / "report.md",
                        "a rating study's analysis (SIMULATED raters: the chain, not a result)"),
                       (work_path(work, "releases"), "versioned release")):
        if path.exists():
            print(f"   {path}: {what}")
