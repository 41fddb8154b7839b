"""The saved text-model folder: written by save_model_folder, read by transformers alone and by our readers."""

import json

import numpy as np
import pytest
import torch

from tgt_dataset.text.encoder import load_tokenizer
from tgt_dataset.text.model_folder import (GESTURE_TYPE, WORD_HEAD_FILE, WORD_SELECTION, WordHead, load_classifier,
                                           load_word_selector, save_model_folder, word_head_spec)
from tgt_dataset.text.word_probs import word_probs_from_token_logits
from training.model import build_model

WORDS = ["It", "was", "a", "gigantic", "basketball", "really"]


@pytest.fixture(scope="module")
def saved(tmp_path_factory):
    d = tmp_path_factory.mktemp("models")
    tok = load_tokenizer("tiny")
    clf = build_model(GESTURE_TYPE, "tiny", settings={"smoothing_window": 5, "augmentation": {"factor": 6},
                                                      "training_mode": "frozen"}, seed=1)
    save_model_folder(clf, tok, d / "plain")  # a fine-tuned model's folder: no word head
    torch.manual_seed(3)
    head = WordHead(64, 3, hidden=8, dropout=0.3)
    clf.config.word_head = word_head_spec([0, -1], 64, 8, 0.3)
    save_model_folder(clf, tok, d / "clf", head)
    sel = build_model(WORD_SELECTION, "tiny", settings={"smoothing_window": 1}, seed=2)
    sel.config.threshold = 0.4
    save_model_folder(sel, tok, d / "sel")
    return d


def test_word_head_spec_keeps_the_saved_format():
    """config.word_head of the folders saved so far; load_word_head reads these keys."""
    assert word_head_spec((0, -1), 64, 8, 0.3) == {"type": "bigru", "layers": [0, -1], "dim_in": 64, "hidden": 8,
                                                   "dropout": 0.3, "file": "word_head.safetensors"}
    assert WORD_HEAD_FILE == "word_head.safetensors"


def test_folder_loads_with_transformers_alone(saved):
    from transformers import AutoModelForTokenClassification, AutoTokenizer

    cfg = json.loads((saved / "clf" / "config.json").read_text())
    assert cfg["architectures"] == ["BertForTokenClassification"]
    assert cfg["id2label"] == {"0": "Beat", "1": "Imagistic", "2": "No-Gesture"}
    assert cfg["smoothing_window"] == 5 and cfg["augmentation"] == {"factor": 6}
    assert cfg["word_pooling"] == "mean_subtoken_logits" and cfg["tgt_task"] == "gesture_type"
    assert {p.name for p in (saved / "clf").iterdir()} >= {"config.json", "model.safetensors", WORD_HEAD_FILE}
    assert not (saved / "plain" / WORD_HEAD_FILE).exists()
    plain = AutoModelForTokenClassification.from_pretrained(saved / "clf", local_files_only=True).eval()
    tok = AutoTokenizer.from_pretrained(saved / "clf", local_files_only=True)
    enc = tok(WORDS, is_split_into_words=True, return_tensors="pt")
    with torch.no_grad():
        logits = plain(**enc).logits[0]
    token_path = load_classifier(saved / "clf", use_word_head=False)
    np.testing.assert_allclose(word_probs_from_token_logits(logits, enc.word_ids(), 5),
                               token_path.word_probs([WORDS])[0], atol=1e-5)
    ours = load_classifier(saved / "clf")
    assert ours.word_head is not None and load_classifier(saved / "plain").word_head is None
    assert not np.allclose(ours.word_probs([WORDS])[0], token_path.word_probs([WORDS])[0])
    pred = ours.predict_words(WORDS)
    assert len(pred) == len(WORDS) and set(pred[0][1]) == {"Beat", "Imagistic", "No-Gesture"}
    assert all(t == max(p, key=p.get) for t, p in pred)


def test_word_head_sees_the_whole_text_and_batches_safely(saved):
    ours = load_classifier(saved / "clf")
    short, long = ["a", "big", "ball"], ["a", "big", "ball", "and", "then", "really", "much", "more"]
    alone = ours.word_probs([long], smooth=False)[0]
    np.testing.assert_allclose(ours.word_probs([short, long], smooth=False)[1], alone, atol=1e-5)  # padding-free
    assert not np.allclose(ours.word_probs([short], smooth=False)[0], alone[:3])  # later words change earlier ones


def test_word_head_file_must_exist(saved, tmp_path):
    import shutil

    shutil.copytree(saved / "clf", tmp_path / "broken")
    (tmp_path / "broken" / "word_head.safetensors").unlink()
    with pytest.raises(Exception, match="word_head.safetensors is missing"):
        load_classifier(tmp_path / "broken")


def test_word_selector_folder(saved):
    sel = load_word_selector(saved / "sel")
    s = sel.score_words(WORDS)
    assert s.shape == (6,) and ((s > 0) & (s < 1)).all() and sel.threshold == 0.4
    assert sel.select(WORDS) == [i for i in range(6) if s[i] >= 0.4]
    with pytest.raises(Exception, match="not a gesture_type"):
        load_classifier(saved / "sel")
