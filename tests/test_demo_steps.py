"""`tgt demo`'s step list: where its text models learn from (no run; the e2e test runs the chain)."""

import pytest

from tgt_dataset.demo import DemoOptions, demo_steps
from tgt_dataset.errors import TgtError


def _args(steps, name):
    return [dict(x.split("=", 1) for x in extra) for n, extra in steps if n == name]


def test_text_models_learn_from_their_own_crowd_labelled_corpus(tmp_path):
    steps = demo_steps(DemoOptions(work=str(tmp_path), seed=7))
    work = str(tmp_path.resolve())
    synths = _args(steps, "synth")
    text = [s for s in synths if s.get("out") == f"{work}/text_synth"]
    assert len(text) == 1 and text[0]["talks"] == "150" and text[0]["seed"] == "3007"
    # its seed is no other corpus's: not the demo's, the lifter's or the held-out one the evaluation uses
    assert text[0]["seed"] not in {s["seed"] for s in synths if s is not text[0]}
    imports = _args(steps, "annotate import")
    assert imports[1]["results"] == f"{work}/text_synth/mturk/batch_results.csv"
    agg = _args(steps, "annotate aggregate")[1]
    assert agg["corpus"] == f"{work}/text_synth/corpus" and agg["out"] == f"{work}/text_annotated"
    for name in ("train classifier", "train word-selector"):
        assert _args(steps, name)[0]["corpus"] == f"{work}/text_annotated"
    # the text corpus is made and labelled before the models that read it
    names = [n for n, _ in steps]
    assert names.index("train classifier") > len(names) - 1 - names[::-1].index("annotate aggregate")


def test_text_talks_zero_keeps_the_demo_annotated_corpus(tmp_path):
    steps = demo_steps(DemoOptions(work=str(tmp_path), text_talks=0))
    assert "corpus" not in _args(steps, "train classifier")[0]  # the workspace default: <work>/annotated
    assert not any(s.get("out", "").endswith("/text_synth") for s in _args(steps, "synth"))
    assert len(_args(steps, "annotate aggregate")) == 1


def test_tiny_preset_keeps_the_text_corpus_small(tmp_path):
    steps = demo_steps(DemoOptions(work=str(tmp_path), preset="tiny", talks=3))
    text = [s for s in _args(steps, "synth") if s.get("out", "").endswith("/text_synth")]
    assert text[0]["talks"] == "3"


def test_negative_text_talks_is_refused_before_any_step(tmp_path):
    with pytest.raises(TgtError, match="text_talks must be 0 .* got -2"):
        demo_steps(DemoOptions(work=str(tmp_path), text_talks=-2))
