import json

import numpy as np
import pytest
import torch

from tgt_dataset.text_encoder import build_inputs, load_tokenizer, pool_by_word, word_head_class, word_token_ids
from training.data import IGNORE
from training.loop import TrainSettings, _token_targets, finetune_step, make_pieces, train_finetune
from training.model import GESTURE_TYPE, WORD_SELECTION, build_model, save_model_folder
from training.predict import load_classifier, load_word_selector, smooth_probs, word_probs_from_token_logits

WORDS = ["It", "was", "a", "gigantic", "basketball", "really"]


def test_smooth_probs_is_a_centred_clipped_window():
    p = np.eye(3)[[0, 0, 1, 2, 2, 2]]
    s = smooth_probs(p, 5)
    np.testing.assert_allclose(s[0], p[:3].mean(0))  # words 0..2 at the start
    np.testing.assert_allclose(s[2], p[0:5].mean(0))
    np.testing.assert_allclose(s[5], p[3:].mean(0))  # words 3..5 at the end
    np.testing.assert_allclose(smooth_probs(p, 1), p)
    np.testing.assert_allclose(smooth_probs(p, 2)[0], p[:2].mean(0))  # even window: one more word on the right
    assert smooth_probs(np.zeros((0, 3)), 5).shape == (0, 3)


def test_mean_of_token_logits_equals_the_head_on_mean_features():
    """Why frozen mode may train the head on pooled features: the head is linear."""
    model = build_model(GESTURE_TYPE, "tiny", settings={}, seed=0).eval()
    tok = load_tokenizer("tiny")
    inputs = build_inputs(tok, [word_token_ids(tok, WORDS)], 64)
    wi = inputs.pop("word_index")
    with torch.no_grad():
        hidden = model.bert(**inputs).last_hidden_state
        a = model.classifier(pool_by_word(hidden, wi, len(WORDS)))
        b = model(**inputs, word_index=wi).word_logits
    torch.testing.assert_close(a, b, atol=1e-5, rtol=1e-5)


@pytest.fixture(scope="module")
def saved(tmp_path_factory):
    d = tmp_path_factory.mktemp("models")
    tok = load_tokenizer("tiny")
    clf = build_model(GESTURE_TYPE, "tiny", settings={"smoothing_window": 5, "augmentation": {"factor": 6},
                                                      "training_mode": "frozen"}, seed=1)
    save_model_folder(clf, tok, d / "plain")  # a fine-tuned model's folder: no word head
    torch.manual_seed(3)
    head = word_head_class()(64, 3, hidden=8, dropout=0.3)
    clf.config.word_head = {"type": "bigru", "layers": [0, -1], "dim_in": 64, "hidden": 8, "dropout": 0.3,
                            "file": "word_head.safetensors"}
    save_model_folder(clf, tok, d / "clf", head)
    sel = build_model(WORD_SELECTION, "tiny", settings={"smoothing_window": 1}, seed=2)
    sel.config.threshold = 0.4
    save_model_folder(sel, tok, d / "sel")
    return d


def test_folder_loads_with_transformers_alone(saved):
    from transformers import AutoModelForTokenClassification, AutoTokenizer

    cfg = json.loads((saved / "clf" / "config.json").read_text())
    assert cfg["architectures"] == ["BertForTokenClassification"]
    assert cfg["id2label"] == {"0": "Beat", "1": "Imagistic", "2": "No-Gesture"}
    assert cfg["smoothing_window"] == 5 and cfg["augmentation"] == {"factor": 6}
    assert cfg["word_pooling"] == "mean_subtoken_logits"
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


def test_selector_token_targets_align_with_inputs():
    tok = load_tokenizer("tiny")
    pieces = [([[5], [6, 7]], [[0], [1, 1]]), ([[8]], [[1]])]
    t = _token_targets(pieces, 16, 5)
    assert t.tolist() == [[0, 0, 1, 1, 0], [0, 1, 0, IGNORE, IGNORE]]  # [CLS] ... [SEP] are 0, padding ignored
    assert build_inputs(tok, [p[0] for p in pieces], 16)["input_ids"].shape == (2, 5)


@pytest.mark.parametrize("task", [GESTURE_TYPE, WORD_SELECTION])
def test_finetune_runs_a_step_on_cpu(task):
    tok = load_tokenizer("tiny")
    model = build_model(task, "tiny", settings={}, seed=0)
    before = model.bert.encoder.layer[0].attention.self.query.weight.detach().clone()
    texts = [WORDS, ["um", "so", "a", "ball"]]
    if task == GESTURE_TYPE:
        targets = [[0, 2, 1, 1, 1, 0], [2, 2, IGNORE, 1]]
        val = [np.array(t) for t in targets]
    else:
        targets = [[[t] * len(w) for t, w in zip([0, 0, 0, 1, 1, 0], word_token_ids(tok, WORDS))],
                   [[0], [0], [0], [1]]]
        val = [np.array([0, 0, 0, 1, 1, 0]), np.array([0, 0, 0, 1])]
    loss = finetune_step(model, tok, task, make_pieces(tok, texts, targets, 64), 64, None, "cpu")
    assert torch.isfinite(loss)
    r = train_finetune(model, tok, task, texts, targets, texts, val, TrainSettings(mode="finetune", epochs=1,
                                                                                   progress=False), max_steps=1)
    assert len(r.history) == 1 and r.history[0]["val_metric"] is not None
    assert not torch.equal(before, model.bert.encoder.layer[0].attention.self.query.weight)
