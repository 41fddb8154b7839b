"""evaluation/appropriateness.py: the type a system shows at each word and frame against the truth's, the
mismatched-speech check, and concept accuracy by the synthetic truth's concept ids."""

from types import SimpleNamespace as NS

import numpy as np
import pandas as pd
import pytest

from evaluation.appropriateness import (clip_counts, concept_hits, confusion, entry_concepts, f1_from_confusion,
                                        plan_frame_types, plan_word_types, shown_type)
from tgt_dataset.records import WordTiming

FPS = 10.0


def _words(texts, start=0.0, dur=0.5):
    return [WordTiming(t, start + i * dur, start + (i + 1) * dur) for i, t in enumerate(texts)]


def _g(type_, start, end, words=(), concept=""):
    return NS(type=type_, start=start, end=end, words=tuple(words), concept=concept)


def test_the_type_shown_is_the_plans_or_its_librarys():
    assert shown_type({"type": "Beat", "library": "beat"}) == "Beat"
    assert shown_type({"type": "random", "library": "imagistic"}) == "Imagistic"
    assert shown_type({"type": "robot", "library": "robot"}) is None
    plan = [{"word_range": [0, 2], "type": "Beat", "start_frame": 0, "end_frame": 10},
            {"word_range": [2, 4], "type": "random", "library": "no_gesture", "start_frame": 10, "end_frame": 20}]
    assert plan_word_types(plan, 5) == ["Beat", "Beat", "No-Gesture", "No-Gesture", None]
    assert plan_frame_types(plan, 22)[9:11] == ["Beat", "No-Gesture"] and plan_frame_types(plan, 22)[-1] is None


def test_macro_f1_counts_an_untyped_item_as_a_miss():
    truth = ["Beat", "Beat", "Imagistic", "No-Gesture", None]
    assert f1_from_confusion(confusion(truth, truth)) == pytest.approx(1.0)
    c = confusion(truth, ["Beat", None, "Imagistic", "No-Gesture", "Beat"])
    assert c.sum() == 4 and c[0, 3] == 1  # the untyped Beat word; the unlabelled word left out
    # Beat: precision 1, recall 1/2 -> 2/3; the others 1
    assert f1_from_confusion(c) == pytest.approx((2 / 3 + 1 + 1) / 3)
    assert np.isnan(f1_from_confusion(confusion([None], ["Beat"])))


def test_concept_accuracy_needs_an_imagistic_entry_of_the_same_concept_at_the_representative_word():
    words = _words(["we", "made", "a", "big", "circle", "today"])
    gest = [_g("Beat", 0.0, 1.5), _g("Imagistic", 1.5, 3.0, ["circle"], "circle")]
    concepts = {"e1": "circle", "e2": "wall"}
    at_circle = [{"word_range": [3, 6], "library": "imagistic", "entry_id": "e1"}]
    assert concept_hits(at_circle, words, gest, concepts) == (1, 1)
    wrong = [{"word_range": [3, 6], "library": "imagistic", "entry_id": "e2"}]
    assert concept_hits(wrong, words, gest, concepts) == (0, 1)
    beat_there = [{"word_range": [0, 4], "library": "imagistic", "entry_id": "e1"},
                  {"word_range": [4, 6], "library": "beat", "entry_id": "b1"}]  # "circle" is word 4
    assert concept_hits(beat_there, words, gest, concepts) == (0, 1)


def test_mismatched_speech_scores_a_system_that_follows_its_speech_lower():
    """Clip i's truth: Beat then Imagistic (i even) or the reverse (i odd). A system that shows the truth of its
    own clip scores 1 on its clips and 0-ish on the next clip's truth; one that ignores speech the same on both."""
    segs, follows, ignores = [], [], []
    for i in range(4):
        words = _words(["a", "b", "c", "d"], start=10.0 * i)
        first, second = ("Beat", "Imagistic") if i % 2 == 0 else ("Imagistic", "Beat")
        segs.append(NS(id=f"s{i}", start=10.0 * i, words=words))
        follows.append(([{"word_range": [0, 2], "type": first, "start_frame": 0, "end_frame": 10},
                         {"word_range": [2, 4], "type": second, "start_frame": 10, "end_frame": 20}], 4))
        ignores.append(([{"word_range": [0, 4], "type": "Beat", "start_frame": 0, "end_frame": 20}], 4))
    gestures_of = {}
    for i, s in enumerate(segs):
        first, second = ("Beat", "Imagistic") if i % 2 == 0 else ("Imagistic", "Beat")
        gestures_of[s.id] = [_g(first, s.start, s.start + 1.0), _g(second, s.start + 1.0, s.start + 2.0)]
    f = clip_counts(segs, follows, gestures_of, True, FPS, {}, [20] * 4)
    i_ = clip_counts(segs, ignores, gestures_of, True, FPS, {}, [20] * 4)
    own, mism = f1_from_confusion(f["type_f1"].sum(0)), f1_from_confusion(f["type_f1_mismatched"].sum(0))
    assert own == pytest.approx(2 / 3) and mism < 0.1  # (No-Gesture absent: its F1 is 0 for every system)
    assert f1_from_confusion(i_["type_f1"].sum(0)) == pytest.approx(f1_from_confusion(i_["type_f1_mismatched"].sum(0)))
    assert f1_from_confusion(f["type_f1_words"].sum(0)) == pytest.approx(2 / 3)
    robot = [([{"word_range": [0, 4], "type": "robot", "library": "robot", "start_frame": 0, "end_frame": 20}], 4)]
    assert clip_counts(segs[:1], robot, gestures_of, True, FPS, {}, [20]) == {}


def test_entry_concepts_come_from_the_truth_of_the_librarys_corpus(tmp_path):
    from tgt_dataset.artifacts import artifact_writer
    from tgt_dataset.corpus import read_corpus, write_corpus
    from tgt_dataset.testing import tiny_corpus_data

    data = tiny_corpus_data(videos=1, concepts=2)
    with artifact_writer(tmp_path / "corpus", "ingest") as w:
        write_corpus(w, data)
    c = read_corpus(tmp_path / "corpus")
    img = [g for g in c.gestures() if g.type == "Imagistic" and g.concept]
    assert img, "the tiny corpus has imagistic gestures with concepts"
    lib = tmp_path / "libraries"
    (lib / "imagistic").mkdir(parents=True)
    rows = [{"id": f"e{k}", "segment": g.segment, "start": g.start + 0.05, "end": g.end - 0.05, "concept": ""}
            for k, g in enumerate(img)]
    pd.DataFrame(rows).to_parquet(lib / "imagistic" / "entries.parquet")
    with artifact_writer(tmp_path / "lib_stage", "build_libraries", inputs={"corpus": c.path}) as w:
        pass
    (lib / "_stage.json").write_text((tmp_path / "lib_stage" / "_stage.json").read_text())
    got = entry_concepts(lib)
    assert got == {f"e{k}": g.concept for k, g in enumerate(img)}
    assert entry_concepts(tmp_path / "nowhere") == {}
