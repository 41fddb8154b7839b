"""CLI handlers of `tgt annotate export|import|aggregate`: plain dict in, typed stage calls, artifacts out,
one summary line printed last."""

from __future__ import annotations

import csv
import logging
from pathlib import Path

from tgt_dataset.artifacts import artifact_writer, check_can_write
from tgt_dataset.corpus import check_out_not_in_chain, gestures_frame, read_corpus, write_overlay
from tgt_dataset.errors import TgtError
from tgt_dataset.ingest.ted_gesture_type import release_dict, write_release

from .aggregate import METHODS, em_options
from .categorical import categorical_labels
from .consensus import ConsensusParams, build_consensus, consensus_agreement, consensus_annotations, workers_estimated
from .hit import ExportParams, export_batch
from .judgements import clips_from_judgements, find_attention_gold, import_results, read_attention_gold, read_judgements
from .workers import FilterParams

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
EM_KEYS = {"max_iter", "tol", "prior_diag", "prior_off", "class_prior_strength"}


def aggregate_command(cfg: dict) -> None:
    _check_keys(cfg, AGGREGATE_KEYS, "annotate aggregate")
    method = str(cfg["method"])
    if method not in METHODS:
        raise TgtError(f"annotate aggregate: method must be one of {', '.join(METHODS)}, got {method!r}")
    em = dict(cfg["em"] or {})
    if set(em) - EM_KEYS:
        raise TgtError(f"annotate aggregate: unknown em.{', em.'.join(sorted(set(em) - EM_KEYS))}; accepted: {', '.join(sorted(EM_KEYS))}")
    options = em_options(method, em)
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


def _aggregate_gestures(cfg: dict, method: str, options: dict) -> None:
    cons = dict(cfg["consensus"] or {})
    unknown = set(cons) - set(ConsensusParams.__dataclass_fields__)
    if unknown:
        raise TgtError(f"annotate aggregate: unknown consensus.{', consensus.'.join(sorted(unknown))}")
    params = ConsensusParams(**{k: float(v) for k, v in cons.items()})
    out = Path(cfg["out"])
    check_can_write(out, bool(cfg["overwrite"]), {"annotations": cfg["annotations"], "corpus": cfg["corpus"]})
    j = read_judgements(cfg["annotations"])
    corpus = read_corpus(cfg["corpus"])
    check_out_not_in_chain(out, corpus)
    clips, notes = clips_from_judgements(j, corpus, bool(cfg["include_filtered"]))
    if not clips:
        raise TgtError(f"{cfg['annotations']}: no kept judgement belongs to a clip of {corpus.path} "
                       f"({len(notes['unknown_clips'])} clips unknown to the corpus)")
    result = build_consensus(clips, method, params, seed=int(cfg["seed"]), frames=bool(cfg["frames"]), options=options)
    crowd = consensus_annotations(result.gestures, corpus, method)
    source = f"crowd:{method}"
    kept = [g for g in corpus.gestures() if g.source != source] if cfg["keep_gestures"] else []
    gestures = kept + crowd
    agreement = consensus_agreement(result)
    release = release_dict(corpus.segments(), crowd,
                           lambda sid: corpus.pose(sid, "3d") if "3d" in corpus.streams(sid) else None)
    with artifact_writer(out, "annotate_aggregate", inputs={"annotations": cfg["annotations"], "corpus": corpus.path},
                         config=cfg, overwrite=bool(cfg["overwrite"])) as w:
        # an overlay on the corpus: only the gesture table is new (segments, words and poses are read from it)
        write_overlay(w, corpus)
        w.write_table("gestures", gestures_frame(gestures))
        w.counts.update(segments=len(corpus), words=int(len(corpus.words_df)), gestures=len(gestures))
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
