"""CLI handlers of `tgt study export|simulate|import|analyze`: plain dict in, typed calls, artifacts out, one summary
line printed last (analyze: `ranking: a > b > ...`)."""

from __future__ import annotations

import csv
import json
import logging
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from annotation.workers import FilterParams
from library_build.generate_stage import GeneratorOptions
from tgt_dataset.artifacts import (artifact_writer, check_can_write, check_can_write_file, check_companion, marked,
                                   read_stage, read_table)
from tgt_dataset.errors import InputError, TgtError
from tgt_dataset.input_guard import read_json
from tgt_dataset.params import Common, build_params, narrow
from tgt_dataset.write_errors import file_written_atomically

from evaluation.external import NpyLayout
from training.motion_baselines import BaselineFolders

from .design import CheckParams
from .simulate import RaterParams

log = logging.getLogger(__name__)


def read_key(study) -> dict:
    """The study's private key (what each blinded stimulus is)."""
    p = Path(study)
    st = read_stage(p)
    if st.get("stage") != "study_export":
        raise InputError(p, f"expected a `tgt study export` folder, got stage {st.get('stage')!r}")
    f = p / "private" / "key.json"
    if not f.is_file():
        raise InputError(f, "the study's key is missing (private/key.json)")
    key = read_json(f, what="a study key (a JSON object)")
    if not isinstance(key, dict):
        raise InputError(f, f"not a study key: a JSON {type(key).__name__}, not an object")
    for k in ("design", "systems", "items", "stimuli", "pages", "sessions"):
        if k not in key:
            raise InputError(f, f"not a study key: no {k!r}")
    return key


def _at_least(o, k: str, lo: int) -> int:
    v = getattr(o, k)
    if v < lo:
        raise TgtError(f"{k} must be at least {lo}, got {v}")
    return v


# -- export -------------------------------------------------------------------------------------------------
@dataclass(frozen=True, kw_only=True)
class StudyExportOptions(GeneratorOptions):
    """configs/study_export.yaml: the study, and the generator's inputs and settings for `ours`."""

    corpus: str
    audio_dir: str
    out: str
    design: str = "parallel"
    question: str = "human_likeness"
    question_text: str | None = ""
    systems: tuple[str, ...] | str = ("ground_truth", "ours", "random", "robot")
    pairs: Any = None  # pairwise: [[a, b], ...] (resolve_pairs checks it)
    answers: str | None = None  # pairwise: five (the GENEA leaderboard's levels; None: five) | three
    reasons: bool | None = None  # pairwise five: ask the reasons (None: when the question has a list)
    segments: int | None = None  # None: the preset's (tgt_dataset/presets.py): 8 / 30
    clip_s: float | None = None  # None: the preset's: any length / the segments nearest 10 s
    texts: tuple[str, ...] | None = None
    split: str = "all"
    sessions: int = 10
    attention: CheckParams = CheckParams()
    audio: bool | None = None  # None: the preset's: true / false for human_likeness (the paper's muted videos)
    size: int = 320
    figure: str | None = None  # avatar | robot (robot_figure.py); None: the preset's (paper: robot for ours vs robot)
    media_base_url: str | None = ""
    tts: str = "espeak"
    npy: NpyLayout = NpyLayout()  # what other systems' .npy files hold (evaluation/external.py)
    bvh_unit: str = "auto"  # other systems' BVH unit (auto | m | cm | mm | inch | cmu), as ingest's
    baselines: BaselineFolders = BaselineFolders()  # yoon2019 / gesticulator model folders (null: the workspace's)


def export_command(cfg: dict) -> None:
    from tgt_dataset.corpus import read_corpus

    from .design import question_text, resolve_pairs
    from .export import export
    from .render import Camera
    from .systems import corpus_items, parse_systems, text_items

    from tgt_dataset.presets import resolve

    cfg = resolve("study export", cfg)  # the preset's segments, clip_s, audio where null (recorded)
    o = build_params(StudyExportOptions, cfg, "study export")
    design = o.design
    if design not in ("parallel", "pairwise"):
        raise TgtError(f"study export: design must be parallel or pairwise, got {design!r}")
    qtext = question_text(design, o.question, o.question_text or "")
    specs = parse_systems(o.systems)
    checks = o.attention
    if not o.audio and checks.mismatch:
        log.warning("audio=false: the mismatched-speech check has no speech to mismatch; attention.mismatch=0 "
                    "turns it off")
    pairs = o.pairs or None
    if pairs is not None:
        if design != "pairwise":
            raise TgtError("study export: pairs= is for design=pairwise")
        resolve_pairs([s.name for s in specs], pairs)  # refuse a bad list before any work
    from .pairwise_votes import resolve_answers

    resolve_answers(design, o.question, o.answers, o.reasons)  # refuse a bad answer setting before any work
    size = _at_least(o, "size", 32)
    figure = o.figure or "avatar"
    if figure not in ("avatar", "robot"):
        raise TgtError(f"study export: figure must be avatar or robot, got {figure!r}")
    out = Path(o.out)
    check_can_write(out, o.overwrite, {"corpus": None if o.texts else o.corpus, "audio_dir": o.audio_dir,
                                       **{k: getattr(o, k) for k in ("libraries", "classifier", "word_selector")},
                                       **{s.name: s.folder for s in specs}})  # before the videos are rendered
    corpus, segments = None, None
    inputs = {}
    if o.texts:
        from tgt_dataset.speech.tts import get_tts

        if any(s.name == "ground_truth" for s in specs):
            raise TgtError("study export: ground_truth needs corpus segments (texts= have no true motion)")

        items = text_items(list(o.texts), get_tts(o.tts))
    else:
        corpus = read_corpus(o.corpus)
        items, segments = corpus_items(corpus, o.audio_dir, o.split, _at_least(o, "segments", 1), o.seed,
                                       target_s=o.clip_s)
        inputs["corpus"] = corpus.path
    for k in ("libraries", "classifier", "word_selector"):
        if any(s.name in ("ours", "ours_paper", "random", "robot") for s in specs) and getattr(o, k):
            inputs[k] = getattr(o, k)
    for s in specs:
        if s.folder is not None:
            inputs[f"system:{s.name}"] = s.folder
        elif s.name in ("yoon2019", "gesticulator"):  # a `tgt train baseline` model folder
            from training.motion_baselines import folder_of

            inputs[f"baseline:{s.name}"] = folder_of(o.baselines, s.name, o.work)
    with artifact_writer(out, "study_export", inputs=inputs, config=cfg, overwrite=o.overwrite) as w:
        counts = export(o, w, specs, items, segments, corpus, design, o.question, qtext, checks,
                        _at_least(o, "sessions", 1), o.seed, o.fps, Camera(size=size), o.audio,
                        o.media_base_url or "", pairs=pairs, answers=o.answers, reasons=o.reasons,
                        figure=figure)
    print(f"exported a {design} study of {counts['systems']} systems on {counts['items']} items: "
          f"{counts['stimuli']} stimulus videos, {counts['pages']} pages, {counts['sessions']} sessions -> {out} "
          f"(upload media/; keep private/ private)")


# -- simulate -----------------------------------------------------------------------------------------------
def read_input_rows(study) -> list[dict]:
    f = Path(study) / "input.csv"
    if not f.is_file():
        raise InputError(f, "the study's MTurk input CSV is missing")
    with open(f, encoding="utf-8", newline="") as fh:
        rows = list(csv.DictReader(fh))
    if not rows or "session_id" not in rows[0] or "pages" not in rows[0]:
        raise InputError(f, "expected the columns session_id, pages (a `tgt study export` input CSV)")
    return rows


@dataclass(frozen=True, kw_only=True)
class SimulateOptions(RaterParams, Common):
    """configs/study_simulate.yaml: the raters' RaterParams, and the truth they answer by."""

    study: str
    truth: Any  # system -> true mean rating (parse_truth checks it)
    out: str
    raters: int = 40


def simulate_command(cfg: dict) -> None:
    from .simulate import parse_truth, simulate_results

    o = build_params(SimulateOptions, cfg, "study simulate")
    key = read_key(o.study)
    truth = parse_truth(o.truth, key["systems"])
    params = narrow(RaterParams, o)
    out = Path(o.out)
    truth_file = out.with_name(out.name + ".truth.json")
    check_can_write_file(out, o.overwrite, {"study": o.study})
    check_companion(truth_file, o.overwrite, "study simulate", beside=out)  # not named by the user
    text, population = simulate_results(key, read_input_rows(o.study), truth, _at_least(o, "raters", 1), params,
                                        o.seed)
    # both or neither; a failed write leaves no temporary and is one line
    with file_written_atomically(out) as tmp, file_written_atomically(truth_file) as truth_tmp:
        tmp.write_text(text, encoding="utf-8")
        truth_tmp.write_text(json.dumps(marked(population, "study simulate"), indent=1) + "\n", encoding="utf-8")
    n_in = sum(not w["attentive"] for w in population["workers"].values())
    print(f"simulated {len(population['workers'])} raters ({n_in} inattentive) answering {len(key['sessions'])} "
          f"sessions -> {out}")


# -- import -------------------------------------------------------------------------------------------------
@dataclass(frozen=True, kw_only=True)
class StudyImportOptions(Common):
    """configs/study_import.yaml: the worker filters of `tgt annotate import`, with a study's defaults."""

    study: str
    results: str
    out: str
    filters: FilterParams = FilterParams(attention_min_agreement=1.0, min_work_time_s=30.0)


def import_command(cfg: dict) -> None:
    from .battles import BATTLE_COLUMNS, is_battle_file
    from .results import import_study

    o = build_params(StudyImportOptions, cfg, "study import")
    results = Path(o.results)
    if not results.is_file():
        raise InputError(results, "the results file is missing (an MTurk batch CSV, or a GENEA battle CSV)")
    if is_battle_file(results):
        return import_battles(o, cfg, results)
    if not Path(o.study).exists():
        raise InputError(results, f"not a battle CSV (expected the columns {','.join(BATTLE_COLUMNS)}), and study "
                         f"{o.study} does not exist: MTurk results need the `tgt study export` folder they answer")
    key = read_key(o.study)
    check_can_write(o.out, o.overwrite, {"study": o.study, "results": results})
    ratings, checks, workers, report, counts = import_study(results, key, o.filters)
    with artifact_writer(o.out, "study_import", inputs={"study": o.study, "results": results}, config=cfg,
                         overwrite=o.overwrite) as w:
        w.write_table("ratings", ratings)
        w.write_table("checks", checks)
        w.write_table("workers", workers)
        w.file("report.md").write_text(report)
        w.counts.update(counts)
    print(f"imported {counts['assignments']} assignments from {counts['workers']} workers: "
          f"{counts['filtered_assignments']} excluded ({counts['checks_failed']} of {counts['checks']} attention "
          f"checks failed), {counts['kept_ratings']} ratings kept -> {o.out} (reasons in report.md)")


def import_battles(o: StudyImportOptions, cfg: dict, results: Path) -> None:
    """A battle CSV (the GENEA leaderboard's votes) becomes a study folder of its own: its systems and inputs come
    from the file; the worker filters are MTurk's and do not apply (the leaderboard filtered its raters)."""
    from .battles import read_battles

    study = Path(o.study)
    check_can_write(study, o.overwrite, {"results": results})
    battles = read_battles(results)
    systems = sorted(set(battles["model_a"]) | set(battles["model_b"]))
    info = {"design": "battles", "systems": systems, "items": sorted(battles["input_code"].unique().tolist()),
            "raters": int(battles["user"].nunique()), "votes": int(len(battles)), "source": results.name}
    with artifact_writer(study, "study_battles", inputs={"results": results}, config=cfg,
                         overwrite=o.overwrite) as w:
        w.write_table("battles", battles)
        w.write_json("battles.json", info)
        w.counts.update(votes=info["votes"], raters=info["raters"], systems=len(systems), items=len(info["items"]))
    print(f"imported {info['votes']} votes of {info['raters']} raters on {len(info['items'])} inputs comparing "
          f"{len(systems)} systems -> {study} (a battle CSV: no MTurk worker filter applies)")


def read_battle_study(study) -> tuple[dict, "pd.DataFrame"] | None:
    """(battles.json, the votes) when `study` is a `tgt study import` of a battle CSV, else None."""
    from .battles import BATTLE_COLUMNS

    p = Path(study)
    if not (p / "battles.json").is_file():
        return None
    if read_stage(p).get("stage") != "study_battles":
        return None
    info = read_json(p / "battles.json", what="a battle study's description (a JSON object)")
    cols = {c: "str" for c in BATTLE_COLUMNS if c != "is_strong"}
    return info, read_table(p / "battles.parquet", {**cols, "is_strong": "bool", "user_order": "int"})


# -- analyze ------------------------------------------------------------------------------------------------
@dataclass(frozen=True, kw_only=True)
class AnalyzeOptions(Common):
    """configs/study_analyze.yaml."""

    study: str
    imported: str
    out: str
    alpha: float = 0.05
    bootstrap: int = 2000
    include_filtered: bool = False
    preset: str = "default"  # tgt_dataset/presets.py fills test when None: wilcoxon_holm / anova_tukey (the paper's)
    test: str | None = None  # parallel: which test ranks (both are reported)
    elo_rounds: int = 10000  # battles: bootstrap rounds over raters of the Elo intervals
    elo_seed: int = 42  # the published bootstrap's seed (NumPy's legacy generator)
    elo_rule: str | None = None  # published (the leaderboard script's pairs) | all_votes (None: published for a
    #                               battle CSV, all_votes for a pairwise study exported here)


def _check_analyze(o: AnalyzeOptions) -> None:
    from .analysis import PARALLEL_TESTS
    from .battles import RULES

    if not 0 < o.alpha < 1:
        raise TgtError(f"study analyze: alpha must be in (0, 1), got {o.alpha}")
    if o.test not in PARALLEL_TESTS:
        raise TgtError(f"study analyze: test must be one of {', '.join(PARALLEL_TESTS)}, got {o.test!r}")
    if o.elo_rule is not None and o.elo_rule not in RULES:
        raise TgtError(f"study analyze: elo_rule must be one of {', '.join(RULES)}, got {o.elo_rule!r}")
    if o.elo_rounds < 0:
        raise TgtError(f"study analyze: elo_rounds must be at least 0, got {o.elo_rounds}")


def analyze_battles_command(o: AnalyzeOptions, cfg: dict, info: dict, battles) -> None:
    from .battles import analyze_battles, elo_json
    from .battles_report import battles_report_md, elo_plot, win_fraction_plot

    res = analyze_battles(battles, o.elo_rounds, o.elo_seed, o.elo_rule or "published", o.alpha)
    with artifact_writer(o.out, "study_analyze", inputs={"study": o.study}, config=cfg, overwrite=o.overwrite) as w:
        elo_plot(w.file("elo.png"), res)
        win_fraction_plot(w.file("win_fraction.png"), res)
        w.write_json("elo.json", elo_json(res))
        w.write_json("results.json", {"design": "battles", **res})
        w.file("report.md").write_text(battles_report_md(res, info.get("source", ""), ["elo.png",
                                                                                         "win_fraction.png"]))
        w.counts.update(votes=res["votes"])
    print(f"analysed {res['votes']} votes of {res['raters']} raters on {len(res['elo'])} systems "
          f"({o.elo_rounds} bootstrap rounds over raters) -> {Path(o.out) / 'report.md'}")
    print("ranking: " + " > ".join(res["ranking"]))


def _pairwise_battles(res: dict, ratings, key: dict, o: AnalyzeOptions, w) -> dict | None:
    """A pairwise study's answers as the leaderboard's votes, and their Elo (elo.json, elo.png) beside the binomial
    tests; None when no page of two systems was answered."""
    from .battles import analyze_battles, elo_json, votes_table
    from .battles_report import elo_plot
    from .pairwise_votes import key_answers, votes_from_ratings

    votes = votes_from_ratings(ratings, key)
    if not len(votes):
        return None
    # our own studies fit every vote unless told: the published rule drops a system that never won strongly in
    # both seats (in a small study, the worst one) and fits nothing of three-level answers (no strong wins)
    rule = "all_votes" if key_answers(key) == "three" else (o.elo_rule or "all_votes")
    b = analyze_battles(votes_table(votes), o.elo_rounds, o.elo_seed, rule, o.alpha)
    res["battles"] = b
    w.write_json("elo.json", elo_json(b))
    elo_plot(w.file("elo.png"), b)
    return b


def analyze_command(cfg: dict) -> None:
    import pandas as pd

    from .analysis import analyze_pairwise, analyze_parallel, velocity_relation
    from .report import boxplot, report_md, significance_plot, velocity_plot
    from .results import RATING_COLUMNS

    from tgt_dataset.presets import resolve

    cfg = resolve("study analyze", cfg)  # the preset's test where null (recorded)
    o = build_params(AnalyzeOptions, cfg, "study analyze")
    _check_analyze(o)
    battle_study = read_battle_study(o.study)
    if battle_study is not None:
        return analyze_battles_command(o, cfg, *battle_study)
    key = read_key(o.study)
    imp = Path(o.imported)
    st = read_stage(imp)
    if st.get("stage") != "study_import":
        raise InputError(imp, f"expected a `tgt study import` artifact, got stage {st.get('stage')!r}")
    ratings = read_table(imp / "ratings.parquet", RATING_COLUMNS)
    foreign = sorted(set(ratings["stimulus"]) - set(key["stimuli"]))
    if foreign:
        raise InputError(imp, f"{len(foreign)} rated stimuli (e.g. {foreign[0]}) are not in the key of study "
                         f"{o.study}: imported from another study's results?")
    if not o.include_filtered:
        ratings = ratings[~ratings["filtered"].astype(bool)]
    if not len(ratings):
        raise InputError(imp, "no rating is left after the exclusions (include_filtered=true analyses all)")
    alpha = o.alpha
    n_boot = _at_least(o, "bootstrap", 100)
    systems = list(key["systems"])
    stim = pd.read_csv(Path(o.study) / "private" / "stimuli.csv", dtype={"stimulus": str, "item": str})
    with artifact_writer(o.out, "study_analyze", inputs={"study": o.study, "imported": imp}, config=cfg,
                         overwrite=o.overwrite) as w:
        if key["design"] == "parallel":
            res = analyze_parallel(ratings, systems, alpha, n_boot, o.seed, o.test)
        else:
            res = analyze_pairwise(ratings, systems, alpha)
            battles = _pairwise_battles(res, ratings, key, o, w)
        vel_df, vel = velocity_relation(ratings, stim, key["design"])
        pictures = []
        if key["design"] == "parallel":
            boxplot(w.file("boxplot.png"), ratings, res["ranking"], key["question_text"])
            pictures.append("boxplot.png")
        by = "Tukey HSD" if res.get("test") == "anova_tukey" else "Holm"
        significance_plot(w.file("significance.png"), res["beats"], res["ranking"], systems,
                          f"significant differences ({by}, α = {alpha:g})")
        velocity_plot(w.file("velocity.png"), vel_df, res["ranking"], vel,
                      "mean rating" if key["design"] == "parallel" else "win share")
        pictures += ["significance.png", "velocity.png"]
        w.write_table("velocity", vel_df)
        w.write_json("results.json", {"design": key["design"], "question": key["question"], "alpha": alpha,
                                      **res, "velocity": vel})
        if key["design"] != "parallel" and battles is not None:
            pictures.append("elo.png")
        report = report_md(key, res, vel, st.get("counts", {}), alpha, n_boot, pictures)
        if key["design"] != "parallel" and battles is not None:
            from .battles_report import elo_section_md

            report = report.replace("\n## Which system beats which", "\n" + elo_section_md(battles)
                                    + "\n## Which system beats which", 1)
        w.file("report.md").write_text(report)
        w.counts.update(ratings=int(len(ratings)))
    print(f"analysed {len(ratings)} ratings of {len(systems)} systems -> {Path(o.out) / 'report.md'}")
    print("ranking: " + " > ".join(res["ranking"]))
