"""What a release was made from, read from its artifacts' `_stage.json` (never assumed): where the poses and
words came from and under which licence, how the 3D was made (the lifter's model, or the source's own motion
capture), and where the gesture labels came from (crowd judgements and their aggregation method, a dataset's
own annotations, the synthetic ground truth). `release.json` keeps it as `provenance`; the dataset card's
"How it was made" is written from it (card.py).

The corpus's chain is read nearest link first (an annotated overlay, its lifted parent, the ingested base):
- `annotate_aggregate`: config.method, counts.workers_used / clips;
- `lift`: inputs.lifter (its `lifter.json`: model, fps, training corpora count and held-out MPJPE), where that
  folder still is, else the release's own copy of the lifter;
- `ingest` (or a corpus a `synth` wrote): config.source, words / audio given, and counts.labels when the source
  carries its own labels (`source=beat`: the mapping, class counts and `dataset`, which names its licence);
- the gestures table's `source` column: how many labels each origin gave.
"""

from __future__ import annotations

import json
from pathlib import Path

from ..provenance import STAGE_FILE

METHODS = {"dawid_skene": "Dawid-Skene", "majority": "majority vote", "one_coin": "a one-coin model (Dawid-Skene "
           "with one accuracy per worker)"}
LIFTER_MODELS = {"martinez2017": "the frame lifter of Martinez et al. (2017)",
                 "temporal": "a temporal convolutional lifter (dilated 1D convolutions over the 2D sequence)"}
# ingest source -> (what the data is, licence). The licences of BEAT / BEAT2 and GENEA 2023 as their licence files
# in ../shared/realdata/ (beat/LICENSE.txt, genea/LICENSE.txt) give them; TED talks as TED's usage policy.
SOURCES = {
    "synth": ("the embedded synthetic TED-like corpus of `tgt synth`", "no third-party rights"),
    "openpose": ("OpenPose 2D of the user's own videos", "that of the videos (TED talks: CC BY-NC-ND 4.0)"),
    "yoon": ("the TED gesture dataset of Yoon et al. (2019)", "TED talks: CC BY-NC-ND 4.0"),
    "ted_gesture_type": ("the TED Gesture-Type release of Teshima et al. (2022)", "TED talks: CC BY-NC-ND 4.0"),
    "beat": ("BEAT / BEAT2 (Liu et al. 2022, 2024)", "CC BY-NC 4.0"),
    "genea": ("GENEA Challenge 2023 data (Talking With Hands 16.2M)", "CC BY-NC 4.0"),
    "h36m": ("Human3.6M", "its own academic licence (research use only)"),
}
UNKNOWN_LICENCE = "not recorded: check the source's own terms"


def _stage(folder) -> dict:
    try:
        rec = json.loads((Path(folder) / STAGE_FILE).read_text())
    except (OSError, ValueError, RecursionError):
        return {}
    return rec if isinstance(rec, dict) else {}


def _lifter_json(folder) -> dict:
    try:
        rec = json.loads((Path(folder) / "lifter.json").read_text())
    except (OSError, ValueError, RecursionError, TypeError):
        return {}
    return rec if isinstance(rec, dict) else {}


def label_origin(source: str) -> str:
    """A gesture `source` value in words."""
    if source.startswith("crowd:"):
        return f"crowd workers' judgements aggregated by {METHODS.get(source[6:], source[6:])}"
    return {"ground_truth": "the synthetic corpus's ground truth (known by construction)",
            "expert": "an expert annotator"}.get(source, f"the source dataset's own annotations ({source})")


def _source_entry(rec: dict) -> dict:
    cfg = rec.get("config") or {}
    src = str(cfg.get("source") or ("synth" if rec.get("stage") == "synth" else "unknown"))
    what, licence = SOURCES.get(src, (f"source={src}", UNKNOWN_LICENCE))
    labels = (rec.get("counts") or {}).get("labels")
    if isinstance(labels, dict) and isinstance(labels.get("dataset"), str):
        what = labels["dataset"]  # the source names itself and its licence (source=beat)
        licence = labels.get("license") or labels.get("licence") or licence
    entry = {"source": src, "data": what, "license": licence}
    for k in ("words", "audio"):
        if cfg.get(k):
            entry[k] = Path(str(cfg[k])).name  # the file or folder's name: no local path in the release
    if isinstance(labels, dict):
        entry["labels"] = {k: v for k, v in labels.items() if k in ("dataset", "gestures", "classes", "map",
                                                                      "mapping", "uncovered")} or labels
    return entry


def lifter_that_lifted(corpus) -> tuple[Path | None, str]:
    """(folder, why) of the lifter whose 3D the corpus carries: the `lift` stage of its chain names it with its
    sha256; the folder is returned only while it still holds those very files (a retrained lifter is not it)."""
    from ..provenance import sha256_input

    for d in corpus.chain:
        rec = _stage(d)
        if rec.get("stage") != "lift":
            continue
        given = (rec.get("inputs") or {}).get("lifter") or {}
        path = Path(str(given.get("path") or ""))
        if not given.get("path") or not path.is_dir():
            return None, f"the lifter {given.get('path')} that lifted {d} is gone"
        if sha256_input(path) != given.get("sha256"):
            return None, f"the lifter in {path} changed since it lifted {d} (sha256 differs)"
        return path, f"the lifter that lifted {d}"
    return None, "no lifting step in the corpus's chain"


def release_provenance(corpus, included: dict | None = None, lifter_copy: Path | None = None) -> dict:
    """The release's provenance (module doc) from the corpus's chain and the gestures it ships."""
    out: dict = {"chain": [], "sources": [], "lifting": None, "aggregation": None, "labels": []}
    for d in corpus.chain:
        rec = _stage(d)
        stage = str(rec.get("stage", ""))
        out["chain"].append(stage)
        cfg = rec.get("config") or {}
        if stage == "annotate_aggregate" and out["aggregation"] is None:
            method = str(cfg.get("method", ""))
            counts = rec.get("counts") or {}
            out["aggregation"] = {"method": method, "name": METHODS.get(method, method),
                                  "workers": counts.get("workers_used"), "clips": counts.get("clips")}
        elif stage == "lift" and out["lifting"] is None:
            lifter = ((rec.get("inputs") or {}).get("lifter") or {})
            info = _lifter_json(lifter.get("path")) or (_lifter_json(lifter_copy) if lifter_copy else {})
            model = str(info.get("model", "")) or None
            result = info.get("result") or {}
            out["lifting"] = {"model": model, "name": LIFTER_MODELS.get(model or "", model or "unknown (its "
                                                                         "lifter.json was not found)"),
                              "lifter_sha256": lifter.get("sha256", ""), "fps": info.get("fps"),
                              "training_corpora": len((info.get("data") or {}).get("corpora") or []),
                              "val_mpjpe_mm": result.get("best_val_mpjpe_mm"),
                              "smooth_3d": cfg.get("smooth_3d")}
        elif stage in ("ingest", "synth"):
            out["sources"].append(_source_entry(rec))
    counts: dict[str, int] = {}
    for s in corpus.gestures_df["source"].astype(str):
        counts[s] = counts.get(s, 0) + 1
    out["labels"] = [{"source": s, "gestures": n, "origin": label_origin(s)} for s, n in sorted(counts.items())]
    return out


def how_it_was_made(prov: dict | None) -> list[str]:
    """The card's "How it was made" paragraphs (a release without provenance: an older one, said so)."""
    if not prov:
        return ["This release predates recorded provenance; see `release.json` and each artifact's `_stage.json`."]
    lines = []
    if prov.get("sources"):
        lines += ["Sources:", "", "| source | data | licence |", "|---|---|---|"]
        lines += [f"| `{s['source']}` | {s['data']} | {s['license']} |" for s in prov["sources"]]
        lines.append("")
    lift = prov.get("lifting")
    if lift:
        extra = []
        if lift.get("val_mpjpe_mm") is not None:
            extra.append(f"held-out MPJPE {float(lift['val_mpjpe_mm']):.1f} mm on its own validation data")
        if lift.get("smooth_3d"):
            extra.append(f"3D smoothed with {lift['smooth_3d']}")
        lines.append(f"3D: lifted from the 2D with {lift['name']}" + (f" ({'; '.join(extra)})" if extra else "")
                     + f", lifter sha256 `{str(lift.get('lifter_sha256', ''))[:12]}`.")
    else:
        lines.append("3D: the sources' own 3D motion (no lifting step).")
    lines.append("")
    labels = prov.get("labels") or []
    if labels:
        lines.append("Gesture labels: " + "; ".join(f"{x['gestures']} from {x['origin']}" for x in labels) + ".")
    agg = prov.get("aggregation")
    if agg and any(str(x["source"]).startswith("crowd:") for x in labels):
        who = f" of {agg['workers']} workers" if agg.get("workers") is not None else ""
        lines.append(f"Crowd judgements{who} on {agg.get('clips')} clips were aggregated by {agg['name']}.")
    for s in prov.get("sources") or []:
        lab = s.get("labels")
        if isinstance(lab, dict) and lab.get("classes"):
            classes = ", ".join(f"{k} {v}" for k, v in lab["classes"].items())
            lines.append(f"`{s['source']}` labels by source class: {classes} (mapping in `release.json`).")
    lines += ["", "Each artifact's `_stage.json` (in `artifacts/`) holds its inputs with hashes, the resolved "
              "configuration, versions and git commit."]
    return lines


def licence_lines(prov: dict | None) -> list[str]:
    if not prov or not prov.get("sources"):
        return ["TED talks themselves are CC BY-NC-ND 4.0; the synthetic corpus of `tgt synth` carries no "
                "third-party rights."]
    return ["The sources' own terms apply: " + "; ".join(f"{s['data']}: {s['license']}" for s in prov["sources"])
            + "."]
