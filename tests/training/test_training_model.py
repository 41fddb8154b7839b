import numpy as np
import pytest
import torch

from tgt_dataset.text.encoder import load_tokenizer
from tgt_dataset.text.model_folder import GESTURE_TYPE, WORD_SELECTION
from tgt_dataset.text.word_batches import build_inputs, pool_by_word, word_token_ids
from training.data import IGNORE
from training.loop import TrainSettings, _token_targets, finetune_step, make_pieces, train_finetune
from training.model import build_model

WORDS = ["It", "was", "a", "gigantic", "basketball", "really"]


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
