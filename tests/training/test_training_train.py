"""Training for real on a tiny corpus with the tiny random BERT (frozen mode, seconds)."""

import json

import numpy as np
import pytest

from tgt_dataset.artifacts import read_stage
from tgt_dataset.errors import ArtifactExistsError, TgtError
from tgt_dataset.text.model_folder import load_classifier, load_word_selector
from training.loop import TrainSettings
from training.selector import train_word_selector
from training.train import train_classifier

FAST = TrainSettings(epochs=10, progress=False)


@pytest.fixture(scope="module")
def trained(training_corpus, tmp_path_factory):
    d = tmp_path_factory.mktemp("trained")
    m = train_classifier(training_corpus, d / "clf", encoder="tiny", settings=FAST)
    s = train_word_selector(training_corpus, d / "sel", encoder="tiny",
                            settings=TrainSettings(epochs=10, progress=False))
    return d, m, s


def test_classifier_artifact(trained):
    d, m, _ = trained
    files = {p.name for p in (d / "clf").iterdir()}
    assert {"config.json", "model.safetensors", "word_head.safetensors", "tokenizer.json", "training_args.json",
            "metrics.json", "confusion.png", "curves.png", "_stage.json"} <= files
    assert read_stage(d / "clf")["stage"] == "train_classifier"
    saved = json.loads((d / "clf" / "metrics.json").read_text())
    assert saved["splits"] == m["splits"] and saved["augmented_train_texts"] == 6 * m["splits"]["train"]
    assert 1 <= saved["best_epoch"] <= len(saved["history"]) <= 10
    assert len(saved["history"]) == 10 or len(saved["history"]) == saved["best_epoch"] + 4  # early stop
    assert saved["token_head"]["test"]["window"]["n_words"] == saved["test"]["window"]["n_words"]
    cfg = json.loads((d / "clf" / "config.json").read_text())
    assert cfg["word_head"]["layers"] == [0, -1] and cfg["word_head"]["dim_in"] == 64


def test_classifier_learns_beyond_the_majority(trained):
    _, m, _ = trained
    test = m["test"]["window"]
    majority = max(v["support"] for v in test["per_class"].values()) / test["n_words"]
    majority_f1 = 2 * majority / (1 + majority) / 3  # macro-F1 of always answering the majority class
    assert test["macro_f1"] > majority_f1 + 0.3
    clf = load_classifier(trained[0] / "clf")
    assert clf.window == m["window"] in (1, 3, 5) and clf.labels == ("Beat", "Imagistic", "No-Gesture")
    assert m["window_candidates"] == [5, 3, 1]
    # the window kept is the best on validation at the best epoch
    best = next(h for h in m["history"] if h["epoch"] == m["best_epoch"])
    assert best["val_window"] == m["window"] and best["val_metric"] == m["val_macro_f1"]
    types = [t for t, _ in clf.predict_words("um so a big ball really important")]
    assert len(types) == 7


def test_word_selector_learns_and_records_its_threshold(trained):
    d, _, s = trained
    assert s["test"]["average_precision"] > 2 * s["test"]["prevalence"]
    sel = load_word_selector(d / "sel")
    cfg = json.loads((d / "sel" / "config.json").read_text())
    assert cfg["threshold"] == pytest.approx(s["threshold"]) == pytest.approx(sel.threshold)
    assert 0 < s["threshold"] < 1


def test_training_is_reproducible(trained, training_corpus, tmp_path):
    d = trained[0]
    train_classifier(training_corpus, tmp_path / "again", encoder="tiny", settings=FAST)
    for f in ("model.safetensors", "word_head.safetensors"):
        assert (tmp_path / "again" / f).read_bytes() == (d / "clf" / f).read_bytes()
    a = json.loads((tmp_path / "again" / "metrics.json").read_text())
    assert a == json.loads((d / "clf" / "metrics.json").read_text())


def test_refuses_to_overwrite_and_leaves_nothing_on_bad_input(trained, training_corpus, corpus_writer, tmp_path,
                                                               monkeypatch):
    import training.train as train_module

    def must_not_train(*a, **kw):
        raise AssertionError("training started although the output exists")

    with monkeypatch.context() as m:
        m.setattr(train_module, "fit_classifier", must_not_train)  # refused before training, not after
        with pytest.raises(ArtifactExistsError):
            train_classifier(training_corpus, trained[0] / "clf", encoder="tiny", settings=FAST)
    bare = corpus_writer(tmp_path / "bare", videos=2)
    import pandas as pd

    g = pd.read_parquet(bare / "gestures.parquet")
    g.iloc[:0].to_parquet(bare / "gestures.parquet", index=False)  # no gestures at all
    with pytest.raises(TgtError, match="no gesture annotations"):
        train_classifier(bare, tmp_path / "m", encoder="tiny", settings=FAST)
    assert not (tmp_path / "m").exists() and not list(tmp_path.glob(".m.tmp*"))


def test_unlabelled_words_are_left_out(corpus_writer, tmp_path):
    corpus = corpus_writer(tmp_path / "gappy", videos=4, gap_words=True)
    m = train_classifier(corpus, tmp_path / "m", encoder="tiny", settings=TrainSettings(epochs=2, progress=False))
    from tgt_dataset.corpus import read_corpus

    n_words = len(read_corpus(corpus).words_df)
    counts = m["train_label_counts"]
    assert sum(counts.values()) < n_words  # the "like" between spans is not counted as any type
    assert np.isfinite(m["history"][-1]["train_loss"])


def test_the_word_head_reads_the_layers_asked_for(training_corpus, tmp_path):
    """head_layers: which encoder layers the frozen word head reads; the folder records them and prediction
    pools the same ones (a head of one layer has half the input width of the default two)."""
    s = train_word_selector(training_corpus, tmp_path / "sel", encoder="tiny",
                            settings=TrainSettings(epochs=3, progress=False, head_layers=(1, -1)))
    cfg = json.loads((tmp_path / "sel" / "config.json").read_text())
    assert cfg["word_head"]["layers"] == [1, -1] and cfg["word_head"]["dim_in"] == 64
    sel = load_word_selector(tmp_path / "sel")
    assert sel.head_layers == (1, -1)
    scores = sel.score_texts([["a", "big", "ball"]])[0]
    assert scores.shape == (3,) and np.all((scores >= 0) & (scores <= 1))
    assert s["test"]["average_precision"] > 0
    one = train_classifier(training_corpus, tmp_path / "clf", encoder="tiny",
                           settings=TrainSettings(epochs=2, progress=False, head_layers=(-1,)))
    assert json.loads((tmp_path / "clf" / "config.json").read_text())["word_head"]["dim_in"] == 32
    assert one["test"]["window"]["n_words"] > 0
    with pytest.raises(TgtError, match="head_layers"):
        TrainSettings(head_layers=()).resolved()
    with pytest.raises(TgtError, match=r"head_layers=\[0, 7\]: this encoder has layers 0 \(embeddings\) to 2"):
        train_word_selector(training_corpus, tmp_path / "bad", encoder="tiny",
                            settings=TrainSettings(epochs=1, progress=False, head_layers=(0, 7)))
    assert not (tmp_path / "bad").exists()
    # the linear token head is trained on the last listed layer and used on the last one: they must agree
    for layers, why in (((0,), "must be the last layer"), ((2, -1), "listed twice")):
        with pytest.raises(TgtError, match=why):
            train_word_selector(training_corpus, tmp_path / "bad", encoder="tiny",
                                settings=TrainSettings(epochs=1, progress=False, head_layers=layers))
    for value in (-1, [0.5, -1], [True, -1], []):
        with pytest.raises(TgtError, match="head_layers"):
            TrainSettings(head_layers=value).resolved()
