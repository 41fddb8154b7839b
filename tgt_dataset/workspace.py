"""The shared workspace (`work=<dir>`, default ./tgt-work): where each stage finds its default inputs and
writes its outputs, so `tgt demo work=W` followed by any command with `work=W` just works."""

from __future__ import annotations

from pathlib import Path

# Sub-paths of the workspace, one per artifact kind: the one place that names them (the configs' defaults
# read them through the CLI's `${ws:<kind>}` resolver).
LAYOUT = {
    "synth": "synth",  # tgt synth output (raw files + corpus/ artifact)
    "corpus": "corpus",  # ingested 2D corpus
    "lifted": "corpus3d",  # corpus with lifted 3D
    "batch": "mturk_batch",  # tgt annotate export: the HIT page and input CSV to upload
    "annotations": "annotations",  # imported crowd judgements and aggregated gestures
    "annotated": "annotated",  # 3D corpus with consensus gestures: the TED Gesture-Type dataset
    "lifter": "models/lifter",
    "classifier": "models/classifier",
    "word_selector": "models/word_selector",
    "fgd_ae": "models/fgd_ae",
    "baselines": "models/baselines",  # tgt train baseline: <name>/ (yoon2019, gesticulator)
    "libraries": "libraries",
    "generated": "generated",
    "eval": "eval",
    "releases": "releases",
    "heldout": "heldout",  # tgt demo: a synthetic corpus of another seed that no model or library has seen
    "lifter_synth": "lifter_synth",  # tgt demo: the lifter's own synthetic corpus (other speakers)
    # tgt demo: the text models' own crowd-labelled synthetic corpus (other speakers), its judgements and consensus
    "text_synth": "text_synth",
    "text_annotations": "text_annotations",
    "text_annotated": "text_annotated",
    "qa": "qa",  # rerun recordings of `tgt qa annotations` and `tgt qa library`
    "study": "study",  # tgt study export
    "beat_export": "exports/beat",  # tgt export beat
    "beat_corpus": "beat_corpus",  # tgt demo: the BEAT export ingested with source=beat
}


def work_dir(work, kind: str) -> str:
    """`<work>/<sub-path>` as text, the workspace exactly as given (`./tgt-work/corpus3d`, not normalised)."""
    if kind not in LAYOUT:
        raise KeyError(f"no workspace folder {kind!r}; known: {', '.join(LAYOUT)}")
    return f"{work}/{LAYOUT[kind]}"


def work_path(work, kind: str) -> Path:
    return Path(work_dir(work, kind))
