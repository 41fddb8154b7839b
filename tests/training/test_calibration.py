"""Prior calibration (training/calibrate.py): a per-class logit bias fitted on validation so that the types the
classifier predicts come in the label shares there; stored in the model folder and applied by every reader."""

import json

import numpy as np
import pytest

from tgt_dataset.text.model_folder import load_classifier
from tgt_dataset.text.word_probs import smooth_probs, softmax, word_probs_from_token_logits
from training.calibrate import PAPER_SHARES, fit_prior_bias, label_shares, predicted_shares
from training.data import IGNORE
from training.loop import TrainSettings
from training.train import train_classifier


def _inflated(seed=0, n_texts=40, n_words=30):
    """Logits of a classifier that knows the labels somewhat but calls class 2 far too often (as a balanced
    loss makes a rare class), with labels 60/30/10 and one unlabelled word a text."""
    rng = np.random.default_rng(seed)
    logits, targets = [], []
    for _ in range(n_texts):
        y = rng.choice(3, size=n_words, p=[0.6, 0.3, 0.1])
        l = rng.normal(0, 1.0, (n_words, 3))
        l[np.arange(n_words), y] += 1.5
        l[:, 2] += 1.2  # the inflation
        y[0] = IGNORE
        logits.append(l)
        targets.append(y)
    return logits, targets


def test_the_bias_restores_the_label_shares_and_helps_where_a_class_was_inflated():
    logits, targets = _inflated()
    zero = np.zeros(3)
    keep = [t != IGNORE for t in targets]
    before = predicted_shares(logits, zero, 1, 3, keep)
    target = label_shares(targets, 3)
    assert before[2] > 2 * target[2]  # the inflated class is over-predicted
    bias = fit_prior_bias(logits, targets, 1)
    after = predicted_shares(logits, bias, 1, 3, keep)
    assert np.abs(after - target).sum() < 0.05 < np.abs(before - target).sum()
    assert bias[2] < bias[0] and abs(bias.mean()) < 1e-9
    # accuracy on these words goes up: the inflation was an error
    y = np.concatenate(targets)
    k = y != IGNORE
    acc = [np.mean(np.concatenate([(l + b).argmax(1) for l in logits])[k] == y[k]) for b in (zero, bias)]
    assert acc[1] > acc[0] + 0.05


def test_the_bias_is_fitted_with_the_window_it_is_used_with():
    logits, targets = _inflated(seed=1)
    keep = [t != IGNORE for t in targets]
    target = label_shares(targets, 3)
    b5 = fit_prior_bias(logits, targets, 5)
    assert np.abs(predicted_shares(logits, b5, 5, 3, keep) - target).sum() < 0.06
    assert not np.allclose(b5, fit_prior_bias(logits, targets, 1))


def test_the_paper_target_moves_the_shares_to_ted_gesture_types():
    logits, targets = _inflated(seed=2)
    keep = [t != IGNORE for t in targets]
    bias = fit_prior_bias(logits, targets, 3, shares=PAPER_SHARES)
    assert np.abs(predicted_shares(logits, bias, 3, 3, keep) - np.array(PAPER_SHARES)).sum() < 0.05
    assert PAPER_SHARES == (0.48, 0.30, 0.22)  # the paper, section 3 (algorithms.md)


def test_a_calibrated_folder_applies_its_bias_in_every_reader(training_corpus, tmp_path):
    m = train_classifier(training_corpus, tmp_path / "clf", encoder="tiny",
                         settings=TrainSettings(epochs=4, progress=False))
    cal = m["calibration"]
    assert cal["method"] == "paper" and set(cal) >= {"label_shares", "target_shares", "word_head", "token_head"}
    after = cal["word_head"]["val_shares_after"]
    gap = sum(abs(after[k] - v) for k, v in cal["target_shares"].items())
    assert gap < sum(abs(cal["word_head"]["val_shares_before"][k] - v) for k, v in cal["target_shares"].items()) \
        or gap < 0.05
    cfg = json.loads((tmp_path / "clf" / "config.json").read_text())
    assert len(cfg["type_bias"]) == 3 and len(cfg["token_head_type_bias"]) == 3
    clf = load_classifier(tmp_path / "clf")
    assert np.allclose(clf.bias, cfg["type_bias"])
    words = "so a big ball was really important to all of us".split()
    raw = clf.word_logits([words])[0]
    assert np.allclose(clf.word_probs([words])[0], smooth_probs(softmax(raw + clf.bias), clf.window))
    plain = load_classifier(tmp_path / "clf", use_word_head=False)
    assert np.allclose(plain.bias, cfg["token_head_type_bias"])
    # the transformers-only path: pooled token logits + config.token_head_type_bias
    pooled = plain.word_logits([words])[0]
    ids = np.repeat(np.arange(len(words)), 1)
    assert np.allclose(word_probs_from_token_logits(pooled, list(ids), plain.window, cfg["token_head_type_bias"]),
                       plain.word_probs([words])[0])


def test_calibration_none_leaves_no_bias(training_corpus, tmp_path):
    m = train_classifier(training_corpus, tmp_path / "clf", encoder="tiny",
                         settings=TrainSettings(epochs=2, progress=False, calibration="none"))
    assert m["calibration"] == {"method": "none"}
    cfg = json.loads((tmp_path / "clf" / "config.json").read_text())
    assert cfg.get("type_bias") is None
    assert np.allclose(load_classifier(tmp_path / "clf").bias, 0)


def test_a_bad_calibration_is_refused():
    from tgt_dataset.errors import TgtError
    with pytest.raises(TgtError, match="calibration='platt'; expected paper, validation or none"):
        TrainSettings(calibration="platt").resolved()
