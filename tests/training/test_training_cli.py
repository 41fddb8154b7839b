"""The four commands through the real `tgt` CLI dispatcher (in-process: hydra compose + handler)."""

import json
import re

import pytest

from tgt_dataset.cli import run
from tgt_dataset.errors import TgtError

TINY = ["encoder=tiny", "progress=false", "lr=0.01"]


@pytest.fixture(scope="module")
def work(training_corpus, tmp_path_factory):
    w = tmp_path_factory.mktemp("work")
    run(["train", "classifier", f"work={w}", f"corpus={training_corpus}", "epochs=10", *TINY])
    run(["train", "word-selector", f"work={w}", f"corpus={training_corpus}", "epochs=10", *TINY])
    return w


def test_train_commands_print_their_summary(work, training_corpus, capsys, tmp_path):
    run(["train", "classifier", f"work={work}", f"corpus={training_corpus}", f"out={tmp_path}/c", "epochs=2",
         "augmentation.factor=2", "window=3", *TINY])
    last = capsys.readouterr().out.strip().splitlines()[-1]
    assert re.fullmatch(rf"classifier {tmp_path}/c: test macro-F1 \d\.\d{{3}} \(no window \d\.\d{{3}}\), "
                        r"val \d\.\d{3}, window 3, \d+ train texts x2, frozen, best epoch [12]", last), last
    cfg = json.loads((tmp_path / "c" / "config.json").read_text())
    assert cfg["smoothing_window"] == 3 and cfg["augmentation"]["factor"] == 2
    assert (work / "models" / "classifier" / "model.safetensors").is_file()
    assert (work / "models" / "word_selector" / "model.safetensors").is_file()


def test_predict_prints_each_word(work, capsys):
    run(["predict", "classifier", f"work={work}", 'text="Um so, it was a big ball!"'])
    lines = capsys.readouterr().out.strip().splitlines()
    assert lines[0].split() == ["word", "type", "Beat", "Imagistic", "No-Gesture", "selector"]
    rows = [l.split() for l in lines[1:-1]]
    assert [r[0] for r in rows] == ["Um", "so", "it", "was", "a", "big", "ball"]
    for r in rows:
        assert r[1] in ("Beat", "Imagistic", "No-Gesture")
        probs = [float(x) for x in r[2:5]]
        assert abs(sum(probs) - 1) < 0.01 and 0 <= float(r[5]) <= 1
    assert re.fullmatch(r"7 words: Beat \d, Imagistic \d, No-Gesture \d", lines[-1])


def test_eval_prints_baselines_ablation_and_the_last_line(work, training_corpus, capsys):
    run(["eval", "classifier", f"work={work}", f"corpus={training_corpus}", "ablation_finetune=false",
         "progress=false"])
    out = capsys.readouterr().out
    lines = out.strip().splitlines()
    assert re.fullmatch(r"macro-F1 \d\.\d{3} majority \d\.\d{3} bow-logreg \d\.\d{3}", lines[-1]), lines[-1]
    assert "split test" in lines[0]  # the training corpus itself: only its test split
    assert any(l.startswith("frozen    x6") and "this model" in l for l in lines)
    assert any(l.startswith("frozen    off") and "retrained" in l for l in lines)
    assert any(l.startswith("finetune") and "skipped" in l for l in lines)
    assert any(l.startswith("word selector") and " AP " in l for l in lines)
    report = json.loads((work / "eval" / "classifier" / "report.json").read_text())
    assert report["split"] == "test" and len(report["ablation"]) == 4
    assert (work / "eval" / "classifier" / "confusion.png").is_file()
    ours = float(lines[-1].split()[1])
    assert ours == pytest.approx(report["ours"]["window"]["macro_f1"], abs=5e-4)


def test_eval_on_another_corpus_uses_all_of_it(work, corpus_writer, tmp_path, capsys):
    other = corpus_writer(tmp_path / "other", videos=3, seed=7)
    run(["eval", "classifier", f"work={work}", f"corpus={other}", "ablation=false", "out=null",
         "word_selector=null", "progress=false"])
    lines = capsys.readouterr().out.strip().splitlines()
    assert "split all: 12 texts" in lines[0]
    assert not any(l.startswith("ablation") for l in lines)


def test_bad_options_fail_in_one_line(work, training_corpus):
    from hydra.errors import HydraException

    with pytest.raises((TgtError, HydraException)):
        run(["train", "classifier", f"work={work}", "+colour=red"])
    with pytest.raises(TgtError, match="mode="):
        run(["train", "classifier", f"work={work}", f"corpus={training_corpus}", "mode=quick", "out=/tmp/x-never",
             *TINY])
    with pytest.raises(TgtError, match="not a local model folder"):
        run(["train", "classifier", f"work={work}", f"corpus={training_corpus}", "encoder=/nonexistent",
             "out=/tmp/x-never"])


@pytest.mark.slow
def test_eval_with_fine_tuned_rows(work, training_corpus, capsys):
    run(["eval", "classifier", f"work={work}", f"corpus={training_corpus}", "ablation_finetune=true", "out=null",
         "progress=false"])
    lines = capsys.readouterr().out.strip().splitlines()
    ft = [l for l in lines if l.startswith("finetune")]
    assert len(ft) == 2 and all("retrained" in l for l in ft)


def test_ablation_over_seeds(work, training_corpus):
    from training.evaluate import evaluate_classifier

    r = evaluate_classifier(work / "models" / "classifier", training_corpus, finetune_ablation=False, ablation_seeds=2,
                            progress=False)
    frozen = [row for row in r["ablation"] if row["mode"] == "frozen"]
    assert all(row["seeds"] == 2 and row["window_sd"] >= 0 for row in frozen)
    assert frozen[0]["source"] == "this model" and frozen[0]["train_s"] > 0  # its second seed was trained


NEW_WORDS = {"huge": "colossal", "ball": "orb", "climb": "ascend"}  # words the tiny corpus never has


def test_eval_reports_words_never_seen_in_training(work, tmp_path, capsys):
    from dataclasses import replace

    from tgt_dataset.testing import tiny_corpus_data, write_corpus_artifact
    from tests.training.conftest import TEXT

    data = tiny_corpus_data(**{**TEXT, "seed": 7})
    segs = [replace(s, words=tuple(replace(w, text=NEW_WORDS.get(w.text, w.text)) for w in s.words))
            for s in data.segments]
    gestures = [replace(g, words=tuple(NEW_WORDS.get(w, w) for w in g.words)) for g in data.gestures]
    write_corpus_artifact(tmp_path / "new_words", replace(data, segments=segs, gestures=gestures), "test_corpus")
    n_new = sum(w.text in NEW_WORDS.values() for s in segs for w in s.words)
    n_remark = sum(w in NEW_WORDS.values() for g in gestures for w in g.words)
    distinct = len({w.text for s in segs for w in s.words} & set(NEW_WORDS.values()))
    assert n_new >= 3 and n_remark > 0 and distinct >= 2
    run(["eval", "classifier", f"work={work}", f"corpus={tmp_path / 'new_words'}", "ablation=false",
         f"out={tmp_path / 'eval'}", "progress=false"])
    lines = capsys.readouterr().out.strip().splitlines()
    assert re.fullmatch(r"macro-F1 \d\.\d{3} majority \d\.\d{3} bow-logreg \d\.\d{3}", lines[-1]), lines[-1]
    unseen = [l for l in lines if l.startswith("unseen words")]
    assert len(unseen) == 1 and f": {n_new} labelled words, {distinct} distinct: macro-F1 ours " in unseen[0], unseen
    assert re.search(r"bow-logreg \d\.\d{3}; accuracy ours", unseen[0])
    sel = [l for l in lines if l.startswith("word selector on unseen words")]
    assert len(sel) == 1 and f"{n_new} words, {distinct} distinct, {n_remark} representative: F1 " in sel[0], sel
    assert "word-prior baseline F1" in sel[0]
    report = json.loads((tmp_path / "eval" / "report.json").read_text())
    u = report["unseen"]
    assert u["words"] == n_new and u["ours"]["n_words"] == u["bow_logreg"]["n_words"] == n_new
    assert set(u["examples"]) <= set(NEW_WORDS.values()) and len(u["examples"]) == distinct
    assert report["ours"]["window"]["n_words"] > n_new  # the overall figures keep every word
    # on the training corpus itself (test split) every word was seen
    run(["eval", "classifier", f"work={work}", f"corpus={tmp_path / 'new_words'}", f"train_corpus={tmp_path / 'new_words'}",
         "ablation=false", "out=null", "word_selector=null", "progress=false"])
    assert any(l.startswith("unseen words (in no training or validation text): 0 labelled words")
               for l in capsys.readouterr().out.splitlines())
