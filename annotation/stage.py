"""CLI handlers of `tgt annotate export|import|aggregate`: plain dict in, typed stage calls, artifacts out,
one summary line printed last."""

from __future__ import annotations

import csv
import logging
from pathlib import Path

import numpy as np
import pandas as pd

from tgt_dataset.artifacts import artifact_writer, check_can_write, read_stage, read_table
from tgt_dataset.corpus import read_corpus, write_corpus
from tgt_dataset.errors import InputError, TgtError
from tgt_dataset.ingest.ted_gesture_type import release_dict, write_release
from tgt_dataset.records import GESTURE_TYPES, GestureAnnotation

from .aggregate import METHODS, aggregate, encode
from .agreement import agreement_report
from .consensus import ClipAnswers, ConsensusParams, build_consensus
from .hit import ExportParams, export_batch
from .judgements import JUDGEMENT_COLUMNS, find_attention_gold, import_results, read_attention_gold
from .mturk import assignments, categorical_answers, read_batch, resolve_column
from .spans import Span
from .workers import FilterParams, filter_assignments

log = logging.getLogger(__name__)

from tgt_dataset.config import COMMON_KEYS  # noqa: E402


def _check_keys(cfg: dict, known: set[str], command: str) -> None:
    unknown = set(cfg) - known - COMMON_KEYS
    if unknown:
        raise TgtError(f"{command}: unknown option(s) {', '.join(sorted(unknown))}; accepted: {', '.join(sorted(known))}")


def _opt_path(value) -> Path | None:
    return None if value in (None, "", "null", "none") else Path(value)


def _filter_params(d: dict, command: str) -> FilterParams:
    known = set(FilterParams.__dataclass_fields__)
    unknown = set(d) - known
    if unknown:
        raise TgtError(f"{command}: unknown filters.{', filters.'.join(sorted(unknown))}; accepted: {', '.join(sorted(known))}")
    return FilterParams(**d)


# -- export -------------------------------------------------------------------------------------------------
EXPORT_KEYS = {"corpus", "out", "attention_rate", "attention_sources", "media", "video_dir", "audio_dir",
               "render_stream", "media_base_url", "split", "limit"}


def export_command(cfg: dict) -> None:
    _check_keys(cfg, EXPORT_KEYS, "annotate export")
    if cfg["render_stream"] not in ("auto", "2d", "3d", "none"):
        raise TgtError(f"annotate export: render_stream must be auto, 2d, 3d or none, got {cfg['render_stream']!r}")
    audio_dir = _opt_path(cfg["audio_dir"])
    if audio_dir is not None and not audio_dir.is_dir():
        log.info("audio_dir %s does not exist: clips get no audio", audio_dir)
        audio_dir = None
    params = ExportParams(attention_rate=float(cfg["attention_rate"]),
                          attention_sources=tuple(cfg["attention_sources"] or ()), media=bool(cfg["media"]),
                          video_dir=_opt_path(cfg["video_dir"]), audio_dir=audio_dir,
                          render_stream=str(cfg["render_stream"]), media_base_url=str(cfg["media_base_url"] or ""),
                          split=str(cfg["split"] or ""), limit=int(cfg["limit"]), seed=int(cfg["seed"]))
    corpus = read_corpus(cfg["corpus"])
    out = Path(cfg["out"])
    with artifact_writer(out, "annotate_export", inputs={"corpus": corpus.path}, config=cfg,
                         overwrite=bool(cfg["overwrite"])) as w:
        counts = export_batch(corpus, w, params)
    print(f"exported {counts['clips']} clips and {counts['attention_clips']} attention checks to {out} "
          f"({counts['media_clips']} with media)")


# -- import -------------------------------------------------------------------------------------------------
IMPORT_KEYS = {"results", "out", "attention_gold", "answer_field", "filters"}


def import_command(cfg: dict) -> None:
    _check_keys(cfg, IMPORT_KEYS, "annotate import")
    results = Path(cfg["results"])
    params = _filter_params(cfg["filters"], "annotate import")
    gold_arg = str(cfg["attention_gold"] or "none")
    gold_path = find_attention_gold(results) if gold_arg == "auto" else _opt_path(gold_arg)
    gold = read_attention_gold(gold_path) if gold_path else None
    check_can_write(cfg["out"], bool(cfg["overwrite"]))
    judgements, workers, report, s = import_results(results, gold, params, str(cfg["answer_field"]))
    inputs = {"results": results}
    if gold_path:
        inputs["attention_gold"] = gold_path
    with artifact_writer(cfg["out"], "annotate_import", inputs=inputs, config=cfg, overwrite=bool(cfg["overwrite"])) as w:
        w.write_table("judgements", judgements)
        w.write_table("workers", workers)
        w.file("report.md").write_text(report)
        w.counts.update(s)
    print(f"imported {s['assignments']} assignments from {s['workers']} workers, {s['filtered_assignments']} filtered")


# -- aggregate ----------------------------------------------------------------------------------------------
AGGREGATE_KEYS = {"annotations", "corpus", "out", "method", "include_filtered", "keep_gestures", "frames",
                  "consensus", "em", "results", "item", "answer", "drop_rejected", "filter_workers", "filters"}


def em_options(method: str, em: dict) -> dict:
    known = {"max_iter", "tol", "prior_diag", "prior_off", "class_prior_strength"}
    if set(em) - known:
        raise TgtError(f"annotate aggregate: unknown em.{', em.'.join(sorted(set(em) - known))}; accepted: {', '.join(sorted(known))}")
    if method == "majority":
        return {}
    base = {"max_iter": int(em.get("max_iter", 100)), "tol": float(em.get("tol", 1e-6)),
            "class_prior_strength": float(em.get("class_prior_strength", 1.0))}
    if method == "one_coin":
        return {**base, "prior_correct": float(em.get("prior_diag", 2.0)), "prior_wrong": float(em.get("prior_off", 1.0))}
    return {**base, "prior_diag": float(em.get("prior_diag", 2.0)), "prior_off": float(em.get("prior_off", 1.0))}


def aggregate_command(cfg: dict) -> None:
    _check_keys(cfg, AGGREGATE_KEYS, "annotate aggregate")
    method = str(cfg["method"])
    if method not in METHODS:
        raise TgtError(f"annotate aggregate: method must be one of {', '.join(METHODS)}, got {method!r}")
    options = em_options(method, dict(cfg["em"] or {}))
    if _opt_path(cfg["results"]) is not None:
        _aggregate_categorical(cfg, method, options)
    else:
        _aggregate_gestures(cfg, method, options)


def _aggregate_categorical(cfg: dict, method: str, options: dict) -> None:
    results, out = Path(cfg["results"]), Path(cfg["out"])
    if cfg["answer"] in (None, ""):
        raise TgtError("annotate aggregate: results= needs answer=<Answer column or crowd-form prefix>")
    if out.suffix.lower() != ".csv":
        raise TgtError(f"annotate aggregate: with results=, out must be a .csv file, got {out}")
    check_can_write(out, bool(cfg["overwrite"]))
    labels_df = categorical_labels(results, str(cfg["item"]), str(cfg["answer"]), method, options, int(cfg["seed"]),
                                   drop_rejected=bool(cfg["drop_rejected"]),
                                   filters=_filter_params(cfg["filters"], "annotate aggregate") if cfg["filter_workers"] else None)
    out.parent.mkdir(parents=True, exist_ok=True)
    tmp = out.with_name(f".{out.name}.tmp")
    labels_df.to_csv(tmp, index=False, quoting=csv.QUOTE_MINIMAL, float_format="%.6f")
    tmp.replace(out)
    n_lab = int((labels_df["label"] != "").sum())
    print(f"aggregated {len(labels_df)} items ({n_lab} labelled) with {method} -> {out}")


def categorical_labels(results: Path, item: str, answer: str, method: str, options: dict, seed: int,
                       drop_rejected: bool = True, filters: FilterParams | None = None) -> pd.DataFrame:
    """One row per item (item, label, confidence) from a plain categorical MTurk batch."""
    batch = read_batch(results)
    a = assignments(batch)
    item_col = resolve_column(batch, item, "Input.")
    if item_col is None:
        raise TgtError(f"{results}: no item column {item!r}; Input columns: {', '.join(batch.input_columns[:10])}")
    labels, bad = categorical_answers(batch, answer)
    use = (labels != "").to_numpy().copy()
    if drop_rejected:
        use &= (a["status"] != "Rejected").to_numpy()
    if filters is not None:
        verdict, _ = filter_assignments(a.assign(duration=np.nan, attention_score=np.nan, answer_problem="", clip=""), filters)
        use &= ~verdict["filtered"].to_numpy()
    item_codes, item_names = encode(batch.table[item_col].astype(str).str.strip())
    worker_codes, worker_names = encode(a["worker"])
    label_codes, label_names = encode(labels[use])
    if len(label_names) < 2:
        label_names = label_names + [f"_unused{k}" for k in range(2 - len(label_names))]
    agg = aggregate(method, item_codes[use], worker_codes[use], label_codes, len(item_names), len(worker_names),
                    len(label_names), seed=seed, **options)
    log.info("%s: %d assignments, %d labels used (%d blank, %d ambiguous), %d workers, EM %d iterations",
             results, len(a), int(use.sum()), bad["blank"], bad["ambiguous"], len(worker_names), agg.n_iter)
    names = np.array(label_names + [""], dtype=object)
    return pd.DataFrame({"item": item_names, "label": names[agg.labels],
                         "confidence": np.round(agg.confidence, 6)})


def read_judgements(path) -> pd.DataFrame:
    p = Path(path)
    stage = read_stage(p)
    if stage.get("stage") != "annotate_import":
        raise InputError(p, f"expected a `tgt annotate import` artifact, got stage {stage.get('stage')!r}")
    return read_table(p / "judgements.parquet", JUDGEMENT_COLUMNS)


def clips_from_judgements(j: pd.DataFrame, corpus, include_filtered: bool) -> tuple[list[ClipAnswers], dict]:
    """Group kept judgements into per-clip answers on the corpus's segments (attention clips left out)."""
    notes = {"unknown_clips": [], "repeat_workers": 0}
    use = j[~j["attention"].astype(bool) & (j["clip"] != "")]
    if not include_filtered:
        use = use[~use["filtered"].astype(bool)]
    known = set(corpus.segment_ids)
    fps_of = dict(zip(corpus.segments_df["id"], corpus.segments_df["fps"]))
    clips = []
    for clip, g in use.groupby("clip", sort=True):
        if clip not in known:
            notes["unknown_clips"].append(clip)
            continue
        seg = corpus.segment(clip)
        workers, spans, seen = [], [], set()
        for (worker, assignment), ga in g.groupby(["worker", "assignment"], sort=True):
            if worker in seen:  # the same worker twice on one clip would vote twice
                notes["repeat_workers"] += 1
                continue
            seen.add(worker)
            ok = ga[(ga["span"] >= 0) & (ga["type"] != "")]
            workers.append(worker)
            spans.append([Span(float(r.start), float(r.end), r.type, tuple(int(w) for w in r.words))
                          for r in ok.itertuples(index=False)])
        wt = np.array([[w.start - seg.start, w.end - seg.start] for w in seg.words], dtype=float).reshape(-1, 2)
        fps = float(fps_of.get(clip, 0.0)) or 25.0
        clips.append(ClipAnswers(clip, seg.duration, workers, spans, wt, fps))
    if notes["unknown_clips"]:
        log.warning("%d clips of the judgements are not in the corpus (e.g. %s); skipped",
                    len(notes["unknown_clips"]), notes["unknown_clips"][0])
    return clips, notes


def consensus_annotations(gestures: pd.DataFrame, corpus, method: str) -> list[GestureAnnotation]:
    out = []
    for clip, g in gestures.groupby("clip", sort=True):
        seg = corpus.segment(clip)
        for k, r in enumerate(g.sort_values("start").itertuples(index=False)):
            words = tuple(seg.words[i].text for i in r.words if 0 <= i < len(seg.words))
            start = min(seg.end, seg.start + float(r.start))
            out.append(GestureAnnotation(segment=clip, start=start, end=max(start, min(seg.end, seg.start + float(r.end))),
                                         type=r.type, words=words, agreement=float(r.agreement),
                                         workers=tuple(r.workers), id=f"{clip}_c{k:03d}", source=f"crowd:{method}"))
    return out


def workers_estimated(result, method: str) -> dict:
    """The worker model fitted on the consensus gestures (words and frames are labelled with it), with each
    worker's number of judgements per level."""
    agg = result.levels["gesture"]
    n = {level: np.bincount(obs[1], minlength=len(result.workers)) for level, obs in result.observations.items()}
    return {"method": method, "labels": GESTURE_TYPES, "fitted_on": "gesture",
            "class_prior": agg.class_prior.round(6).tolist(), "iterations": agg.n_iter, "converged": agg.converged,
            "workers": {w: {"n": {level: int(c[j]) for level, c in n.items()},
                            "accuracy": round(float(agg.worker_accuracy[j]), 6),
                            "confusion": agg.confusion[j].round(6).tolist()}
                        for j, w in enumerate(result.workers)}}


def _aggregate_gestures(cfg: dict, method: str, options: dict) -> None:
    cons = dict(cfg["consensus"] or {})
    unknown = set(cons) - set(ConsensusParams.__dataclass_fields__)
    if unknown:
        raise TgtError(f"annotate aggregate: unknown consensus.{', consensus.'.join(sorted(unknown))}")
    params = ConsensusParams(**{k: float(v) for k, v in cons.items()})
    out = Path(cfg["out"])
    check_can_write(out, bool(cfg["overwrite"]))
    j = read_judgements(cfg["annotations"])
    corpus = read_corpus(cfg["corpus"])
    clips, notes = clips_from_judgements(j, corpus, bool(cfg["include_filtered"]))
    if not clips:
        raise TgtError(f"{cfg['annotations']}: no kept judgement belongs to a clip of {corpus.path} "
                       f"({len(notes['unknown_clips'])} clips unknown to the corpus)")
    result = build_consensus(clips, method, params, seed=int(cfg["seed"]), frames=bool(cfg["frames"]), options=options)
    crowd = consensus_annotations(result.gestures, corpus, method)
    data = corpus.load()
    source = f"crowd:{method}"
    kept = [g for g in data.gestures if g.source != source] if cfg["keep_gestures"] else []
    data.gestures = kept + crowd
    agreement = {}
    for level, (item, worker, label, n_items) in result.observations.items():
        agreement[level] = agreement_report(item, worker, label, result.levels[level].labels, n_items,
                                            len(result.workers), GESTURE_TYPES, result.workers)
    release = release_dict(data.segments, crowd, lambda sid: data.poses.get(sid, {}).get("3d"))
    with artifact_writer(out, "annotate_aggregate", inputs={"annotations": cfg["annotations"], "corpus": corpus.path},
                         config=cfg, overwrite=bool(cfg["overwrite"])) as w:
        write_corpus(w, data)
        w.write_table("consensus_gestures", result.gestures)
        w.write_table("word_labels", result.words)
        if cfg["frames"]:
            w.write_table("frame_labels", result.frames)
        w.write_json("agreement.json", agreement)
        w.write_json("workers_estimated.json", workers_estimated(result, method))
        write_release(w.file("ted_gesture_type.pickle"), release)
        w.counts.update(clips=len(clips), crowd_gestures=len(crowd), workers_used=len(result.workers),
                        unknown_clips=len(notes["unknown_clips"]))
    kappa = agreement["gesture"]["fleiss_kappa"]
    print(f"aggregated {len(crowd)} gestures on {len(clips)} clips from {len(result.workers)} workers with {method} "
          f"(Fleiss' kappa {kappa if kappa is None else round(kappa, 3)}) -> {out}")
