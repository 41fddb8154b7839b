"""The shared workspace (`work=<dir>`, default ./tgt-work): where each stage finds its default inputs and
writes its outputs, so `tgt demo work=W` followed by any command with `work=W` just works."""

from __future__ import annotations

from pathlib import Path

# Sub-paths of the workspace, one per artifact kind (configs interpolate the same names).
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
    "libraries": "libraries",
    "generated": "generated",
    "eval": "eval",
    "releases": "releases",
}


def work_path(work, kind: str) -> Path:
    return Path(work) / LAYOUT[kind]
