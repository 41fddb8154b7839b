"""The dataset card says what was run, read from the artifacts' `_stage.json` (tgt_dataset/release/
provenance_card.py): the lifter's model, the aggregation method, the sources and their licences, and labels
that come from a dataset's own annotations instead of a crowd."""

from __future__ import annotations

import json
from dataclasses import replace

from tests.release.chains import lift_and_aggregate
from tgt_dataset.artifacts import artifact_writer
from tgt_dataset.corpus import write_corpus
from tgt_dataset.release.build import build_release
from tgt_dataset.testing import tiny_corpus_data

CITE = "@misc{x, title={t}}"


def _ingested(path, source: str, gesture_source: str, labels: dict | None = None):
    """A corpus as `tgt ingest source=<source>` records it (config.source; counts.labels for a labelled source)."""
    data = tiny_corpus_data(videos=3, remark_words=2)
    data = replace(data, gestures=[replace(g, source=gesture_source) for g in data.gestures])
    with artifact_writer(path, "ingest", config={"source": source, "words": "/home/me/talks/words",
                                                  "audio": None}) as w:
        write_corpus(w, data)
        if labels:
            w.counts["labels"] = labels
    return path


def _lifter_folder(path, model: str):
    path.mkdir(parents=True)
    (path / "lifter.json").write_text(json.dumps({"model": model, "fps": 25.0, "data": {"corpora": ["a", "b"]},
                                                  "result": {"best_val_mpjpe_mm": 41.5}}))
    return path


def _card(corpus, root):
    return (build_release("1.0.0", corpus, root, {}, name="T", license="mit", citation=CITE) / "README.md").read_text()


def test_card_of_a_crowd_labelled_lifted_corpus_names_the_lifter_and_the_method(tmp_path):
    base = _ingested(tmp_path / "corpus", "openpose", "ground_truth")
    lifter = _lifter_folder(tmp_path / "lifter", "temporal")
    annotated = lift_and_aggregate(tmp_path, base, lifter, method="majority", lift_config={"smooth_3d": "whittaker"},
                                   counts={"workers_used": 7, "clips": 3})
    card = _card(annotated, tmp_path / "rel")
    made = card.split("## How it was made")[1].split("## Licence")[0]
    assert "Martinez" not in made and "Dawid-Skene" not in made
    assert "temporal convolutional lifter" in made and "41.5 mm" in made and "whittaker" in made
    assert "aggregated by majority vote" in made and "7 workers on 3 clips" in made
    assert "| `openpose` | OpenPose 2D of the user's own videos |" in made
    rec = json.loads((tmp_path / "rel" / "1.0.0" / "release.json").read_text())
    assert rec["provenance"]["lifting"]["model"] == "temporal"
    assert rec["provenance"]["aggregation"]["method"] == "majority"
    assert rec["provenance"]["sources"][0]["words"] == "words"  # a name, not the local path


def test_card_of_a_corpus_with_its_own_labels_says_so(tmp_path):
    """A BEAT take ingested with its semantic labels (source=beat records counts.labels): no crowd, no lifter."""
    labels = {"dataset": "BEAT / BEAT2 (Liu et al. 2022, 2024), CC BY-NC 4.0", "license": "CC BY-NC 4.0",
              "classes": {"beat": 5, "iconic": 4}, "gestures": {"Beat": 5, "Imagistic": 4}}
    corpus = _ingested(tmp_path / "corpus", "beat", "beat_sem", labels)
    card = _card(corpus, tmp_path / "rel")
    made = card.split("## How it was made")[1].split("## Licence")[0]
    assert "Martinez" not in made and "Dawid-Skene" not in made and "crowd" not in made.lower()
    assert "the source dataset's own annotations (beat_sem)" in made
    assert "no lifting step" in made and "beat 5, iconic 4" in made
    licence = card.split("## Licence")[1].split("## Citation")[0]
    assert "BEAT / BEAT2" in licence and "CC BY-NC 4.0" in licence and "TED talks" not in licence
