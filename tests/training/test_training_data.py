import numpy as np
import pytest

from tgt_dataset.corpus import read_corpus
from tgt_dataset.errors import TgtError
from tgt_dataset.records import GestureAnnotation, WordTiming
from training.data import (IGNORE, LABEL_ID, TextExample, assign_splits, examples_from_corpus, paper_split,
                           remark_token_targets, selector_targets, split_counts, word_labels, word_targets)

B, I, N = LABEL_ID["Beat"], LABEL_ID["Imagistic"], LABEL_ID["No-Gesture"]


def g(start, end, type_, words=()):
    return GestureAnnotation(segment="s", start=start, end=end, type=type_, words=tuple(words))


def test_word_type_is_the_span_holding_its_midpoint():
    words = [WordTiming("a", 0.0, 0.4), WordTiming("b", 0.8, 1.4), WordTiming("c", 1.5, 1.9), WordTiming("d", 3.0, 3.2)]
    spans = [g(0.0, 1.0, "Beat"), g(1.0, 2.0, "Imagistic")]
    # "b" starts in the Beat span but its midpoint (1.1) is in the Imagistic one; "d" is in no span
    assert word_labels(words, spans) == [B, I, I, IGNORE]
    assert word_labels(words, spans, uncovered="no_gesture") == [B, I, I, N]


def test_overlapping_spans_take_the_shortest():
    words = [WordTiming("x", 1.0, 1.2)]
    assert word_labels(words, [g(0.0, 5.0, "Beat"), g(0.9, 1.5, "No-Gesture")]) == [N]


def test_bad_uncovered_policy():
    with pytest.raises(TgtError):
        word_labels([], [], uncovered="beat")


def test_examples_from_corpus(training_corpus):
    corpus = read_corpus(training_corpus)
    ex = examples_from_corpus(corpus)
    assert len(ex) == 24
    e = ex[0]
    assert len(e.words) == len(e.labels) and all(l in (B, I, N) for l in e.labels)
    # representative words: the Imagistic gestures' words in time order
    gs = sorted(corpus.gestures(e.id), key=lambda x: x.start)
    assert e.remark == tuple(w for x in gs if x.type == "Imagistic" for w in x.words) and e.remark
    with pytest.raises(TgtError, match="no gesture annotations"):
        examples_from_corpus(read_corpus(training_corpus), sources=["crowd:"])


def _texts(n_videos, per_video, split="train"):
    return [TextExample(id=f"v{v}_{k}", video=f"v{v}", speaker=f"p{v % 3}", split=split, words=("w",), labels=(B,))
            for v in range(n_videos) for k in range(per_video)]


def test_splits_keep_videos_whole_and_are_seeded():
    ex = assign_splits(_texts(30, 4), by="auto", seed=1)  # the field says train only: re-split by video
    by_video = {}
    for e in ex:
        by_video.setdefault(e.video, set()).add(e.split)
    assert all(len(s) == 1 for s in by_video.values())
    c = split_counts(ex)
    assert c["test"] >= 12 and c["val"] >= 12 and c["train"] > 60
    assert ex == assign_splits(_texts(30, 4), by="auto", seed=1)
    assert ex != assign_splits(_texts(30, 4), by="auto", seed=2)
    spk = assign_splits(_texts(30, 4), by="speaker", fractions=(0.6, 0.2, 0.2))
    assert all(len({e.split for e in spk if e.speaker == p}) == 1 for p in ("p0", "p1", "p2"))


def test_field_split_is_kept_and_checked():
    ex = _texts(2, 2) + _texts(1, 2, split="test")
    assert assign_splits(ex, by="auto") == ex
    with pytest.raises(TgtError, match="not one of"):
        assign_splits(_texts(2, 2, split="holdout"), by="field")


def test_paper_split_sizes():
    c = split_counts(paper_split(_texts(1391, 1), seed=0))
    assert c == {"train": 1000, "val": 112, "test": 279}
    c = split_counts(paper_split(_texts(139, 1), seed=0))  # a tenth of the data: the same proportions
    assert (c["val"], c["test"]) == (12, 28)


def test_remark_targets_as_the_authors_build_them():
    cls, sep = 101, 102
    # text: [CLS] the big ball and the ball [SEP]; remark "ball ball" matches both "ball"s, in order
    assert remark_token_targets([cls, 1, 2, 3, 4, 1, 3, sep], [3, 3]) == [0, 0, 0, 1, 0, 0, 1, 0]
    # the walk is greedy and in order: remark "the ball" takes the first "the"
    assert remark_token_targets([1, 2, 3], [1, 3]) == [1, 0, 1]


def test_selector_targets_per_word_and_unmatched_remark():
    words = [[1], [2, 5], [3]]  # the second word has two sub-tokens
    t, dropped = selector_targets(words, [[9], [2, 5], [3]])  # 9 is nowhere in the text: dropped, not blocking
    assert t == [[0], [1, 1], [1]] and dropped == 1
    assert word_targets(t) == [0, 1, 1]
    assert word_targets([[0, 1], [0]]) == [1, 0]
    assert np.array_equal(word_targets(selector_targets([[1], [2]], [])[0]), [0, 0])
