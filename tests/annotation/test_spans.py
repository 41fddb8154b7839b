"""Answer parsing and span -> frame / word labels."""

from __future__ import annotations

import json

import numpy as np
import pytest

from annotation.spans import Span, frame_agreement, frame_labels, parse_answer, word_labels


def test_parse_answer_contract_and_repairs():
    text = json.dumps({"spans": [{"start": 0.42, "end": 1.8, "type": "Imagistic", "words": [3, 4]},
                                 {"start": "3.1", "end": "1.8", "type": "beat", "words": []},
                                 {"start": 2.0, "end": 9.0, "type": "No Gesture", "words": [99, "x"]},
                                 {"start": 1.0, "type": "Beat"},
                                 {"start": 1.0, "end": 2.0, "type": "Wave"}],
                       "comment": "hi", "clip_id": "c1"})
    spans, comment, problem = parse_answer(text, duration=5.0, n_words=10)
    assert problem == "" and comment == "hi" and len(spans) == 5
    assert spans[0].span == Span(0.42, 1.8, "Imagistic", (3, 4)) and spans[0].problem == ""
    assert spans[1].span == Span(1.8, 3.1, "Beat") and "swapped" in spans[1].problem
    assert spans[2].span.end == 5.0 and spans[2].span.type == "No-Gesture"
    assert "clipped" in spans[2].problem and "outside the transcript" in spans[2].problem and "not an index" in spans[2].problem
    assert spans[3].span is None and "numeric start and end" in spans[3].problem
    assert spans[4].span is None and "unknown type" in spans[4].problem


def test_parse_answer_whole_answer_problems():
    assert parse_answer("")[2] == "empty answer"
    assert parse_answer(None)[2] == "empty answer"
    assert "not JSON" in parse_answer("{spans: 1")[2]
    assert "list 'spans'" in parse_answer('{"spans": 3}')[2]
    spans, _, problem = parse_answer('[{"start": 0, "end": 1, "type": "Beat"}]')  # a bare list is accepted
    assert problem == "" and spans[0].span.type == "Beat"


def test_frame_labels_centre_rule():
    spans = [Span(0.0, 0.2, "Beat"), Span(0.2, 0.5, "Imagistic")]
    lab = frame_labels(spans, 15, fps=25.0)  # frame centres at 0.02, 0.06, ...
    assert lab[:5].tolist() == [0] * 5  # centres 0.02..0.18 < 0.2
    assert lab[5:12].tolist() == [1] * 7  # 0.22..0.46
    assert lab[12:].tolist() == [-1] * 3


def test_word_labels_longest_overlap():
    spans = [Span(0.0, 1.0, "Beat"), Span(1.0, 2.0, "No-Gesture")]
    starts = np.array([0.1, 0.9, 1.5, 2.5, 1.2])
    ends = np.array([0.4, 1.3, 1.6, 2.9, 1.2])  # the last word has no duration
    assert word_labels(spans, starts, ends).tolist() == [0, 2, 2, -1, 2]
    assert word_labels([], starts, ends).tolist() == [-1] * 5


def test_frame_agreement():
    gold = [Span(0.0, 1.0, "Beat"), Span(1.0, 2.0, "Imagistic")]
    assert frame_agreement(gold, gold) == pytest.approx(1.0)
    half = [Span(0.0, 1.0, "Beat"), Span(1.0, 2.0, "Beat")]
    assert frame_agreement(half, gold) == pytest.approx(0.5, abs=0.01)
    assert frame_agreement([], gold) == 0.0
    assert np.isnan(frame_agreement(gold, []))
