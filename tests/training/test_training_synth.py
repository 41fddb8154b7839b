"""Integration on the synthetic corpus (`tgt synth`), with the packaged MiniLM once."""

import importlib.util
import re

import pytest

from tgt_dataset.cli import run

pytestmark = [pytest.mark.slow,
              pytest.mark.skipif(importlib.util.find_spec("tgt_dataset.synth.stage") is None,
                                 reason="tgt synth is not in this checkout")]


@pytest.fixture(scope="module")
def synth(tmp_path_factory):
    d = tmp_path_factory.mktemp("synth")
    run(["synth", f"out={d}/train", "talks=3", "seed=0", "progress=false"])
    run(["synth", f"out={d}/unseen", "talks=2", "seed=1", "progress=false"])
    return d


def test_minilm_on_the_synthetic_corpus(synth, tmp_path, capsys):
    work = tmp_path / "w"
    run(["train", "classifier", f"work={work}", f"corpus={synth}/train", "progress=false"])
    run(["train", "word-selector", f"work={work}", f"corpus={synth}/train", "progress=false"])
    capsys.readouterr()
    run(["eval", "classifier", f"work={work}", f"corpus={synth}/unseen", "ablation_finetune=false", "out=null",
         "progress=false"])
    lines = capsys.readouterr().out.strip().splitlines()
    assert "split all" in lines[0]  # another corpus: all of it
    m = re.fullmatch(r"macro-F1 (\d\.\d+) majority (\d\.\d+) bow-logreg (\d\.\d+)", lines[-1])
    assert m, lines[-1]
    ours, majority = float(m.group(1)), float(m.group(2))
    assert ours > majority + 0.15  # three talks are too few to ask more (docs/training.md has the real figures)
    sel = next(l for l in lines if l.startswith("word selector"))
    ap = float(re.search(r" AP (\d\.\d+)", sel).group(1))
    prevalence = float(re.search(r"prevalence (\d\.\d+)", sel).group(1))
    assert ap > 2 * prevalence
    run(["predict", "classifier", f"work={work}", "text='the ball was huge and round'"])
    assert capsys.readouterr().out.strip().splitlines()[-1].startswith("6 words:")
