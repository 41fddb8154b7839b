"""One encoder pass gives exactly what the classifier, the selector and the imagistic encoder give separately,
and is refused when a model's encoder differs."""

import numpy as np
import pytest

torch = pytest.importorskip("torch")


def word_model(cls, enc, n_labels, seed, **kw):
    from transformers import BertConfig, BertForTokenClassification

    from tgt_dataset.text.model_folder import WordHead

    cfg = BertConfig(**enc.model.config.to_dict())
    cfg.num_labels = n_labels
    cfg.id2label = {i: l for i, l in enumerate(("Beat", "Imagistic", "No-Gesture")[:n_labels] or ("x",))}
    cfg.word_head = {"layers": [0, -1], "dim_in": 2 * cfg.hidden_size, "hidden": 8}
    model = BertForTokenClassification(cfg).eval()
    model.bert.load_state_dict(enc.model.state_dict(), strict=False)
    torch.manual_seed(seed)
    head = WordHead(2 * cfg.hidden_size, n_labels, 8, 0.0).eval()
    return cls(model, enc.tokenizer, "cpu", word_head=head, **kw)


def test_shared_pass_equals_separate_calls():
    from library_build.shared_pass import SharedTextPass
    from tgt_dataset.text.encoder import encode_word_lists, load_text_encoder
    from tgt_dataset.text.model_folder import GestureTypeClassifier, WordSelector

    enc = load_text_encoder("tiny")
    clf = word_model(GestureTypeClassifier, enc, 3, 1, window=1)
    sel = word_model(WordSelector, enc, 1, 2)
    shared = SharedTextPass.maybe(clf, sel, enc)
    assert shared is not None
    words = "so the enormous globe kept spinning around and around".split()
    probs, scores, emb = shared.analyse(words)
    np.testing.assert_allclose(probs, clf.word_probs([words], smooth=False)[0], atol=1e-5)
    np.testing.assert_allclose(scores, sel.score_words(words), atol=1e-5)
    np.testing.assert_allclose(emb, encode_word_lists([words], enc)[0], atol=1e-5)
    # a model whose encoder was changed (fine-tuned) is not shared
    with torch.no_grad():
        next(sel.model.bert.parameters()).add_(0.01)
    assert SharedTextPass.maybe(clf, sel, enc) is None
    assert SharedTextPass.maybe(word_model(GestureTypeClassifier, enc, 3, 1, window=1), None, enc) is not None
