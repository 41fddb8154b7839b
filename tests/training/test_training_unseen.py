"""The evaluation's restriction to words never seen in training, on hand-made texts and probabilities."""

import numpy as np

from training.data import IGNORE, TextExample, unseen_masks, vocabulary, word_key
from training.evaluate import unseen_report


def _text(i, words, labels):
    return TextExample(id=f"t{i}", video="v", speaker="s", split="test", words=tuple(words), labels=tuple(labels))


def _onehot(classes):
    p = np.zeros((len(classes), 3))
    p[np.arange(len(classes)), classes] = 1.0
    return p


def test_word_keys_ignore_case_and_punctuation():
    assert word_key("Colossal,") == word_key("colossal.") == "colossal"
    train = [_text(0, ["So", "a", "big", "ball."], [2, 1, 1, 1])]
    assert vocabulary(train) == {"so", "a", "big", "ball"}
    masks = unseen_masks([_text(1, ["A", "colossal", "Ball!"], [1, 1, 1])], vocabulary(train))
    assert masks[0].tolist() == [False, True, False]


def test_unseen_report_scores_only_the_unseen_labelled_words():
    seen = {"so", "we", "built", "a", "ball"}
    texts = [_text(0, ["So", "we", "built", "a", "colossal", "ball"], [2, 0, 0, 1, 1, 1]),
             _text(1, ["So", "an", "orb"], [2, IGNORE, 1])]  # "an" is unseen but unlabelled: not counted
    truth = [np.array([2, 0, 0, 1, 1, 1]), np.array([2, 0, 1])]
    right_only_unseen = [_onehot([1, 1, 1, 0, 1, 0]), _onehot([1, 1, 1])]  # wrong on seen words
    wrong_only_unseen = [_onehot(t) for t in truth]
    wrong_only_unseen[0][4] = [1, 0, 0]
    wrong_only_unseen[1][2] = [1, 0, 0]
    u = unseen_report({"ours": (right_only_unseen, 1), "bow_logreg": (wrong_only_unseen, 1)}, texts, seen)
    assert u["words"] == 2 and u["distinct"] == 2 and u["examples"] == ["colossal", "orb"]
    assert u["ours"]["accuracy"] == 1.0 and u["ours"]["n_words"] == 2
    assert u["bow_logreg"]["accuracy"] == 0.0
    none = unseen_report({"ours": (right_only_unseen, 1)}, texts, seen | {"colossal", "orb", "an"})
    assert none["words"] == 0 and "ours" not in none
