"""Pure pieces of the synthetic corpus: config, lexicon, grammar, IK, splits, MTurk dates."""

import numpy as np
import pytest

from tgt_dataset.errors import TgtError
from tgt_dataset.synth import grammar, lexicon
from tgt_dataset.synth.config import make_config
from tgt_dataset.synth.crowd import agreement, mturk_date
from tgt_dataset.synth.forms import FORMS
from tgt_dataset.synth.motion import ELBOW_MIN_DEG, minjerk, two_bone_ik
from tgt_dataset.synth.realism import phase_durations
from tgt_dataset.synth.rng import stream, token
from tgt_dataset.synth.speakers import sample_speaker, talk_speaker_index
from tgt_dataset.synth.stage import assign_splits


def test_config_rejects_unknown_and_bad_keys():
    assert make_config().talks == 3
    with pytest.raises(TgtError, match="unknown option"):
        make_config(bogus=1)
    with pytest.raises(TgtError, match="motion.nope"):
        make_config(motion={"nope": 1})
    with pytest.raises(TgtError, match="list of 2"):
        make_config(gap_s=[1.0])
    with pytest.raises(TgtError, match="talks"):
        make_config(talks=0)
    cfg = make_config(crowd={"assignments": [2, 3]}, camera={"distance_m": [3, 4]})
    assert cfg.crowd.assignments == (2, 3) and cfg.camera.distance_m == (3.0, 4.0)


def test_lexicon_has_30_concepts_with_forms_and_disjoint_words():
    assert len(lexicon.CONCEPTS) >= 30
    names = {c.name for c in lexicon.CONCEPTS}
    assert {"big", "circle", "up", "small", "wall", "explode", "grow", "down", "left", "right"} <= names
    for c in lexicon.CONCEPTS:
        assert c.synonyms and c.name in FORMS
    syn = [s for c in lexicon.CONCEPTS for s in c.synonyms]
    assert len(syn) == len(set(syn))  # a synonym names one concept
    assert not set(syn) & lexicon.ordinary_words()


def test_grammar_chunks_carry_their_concept_words():
    rng = np.random.default_rng(0)
    for _ in range(300):
        chunks = grammar.clip_chunks(rng, 3, 0.6)
        for ch in chunks:
            assert ch.tokens and all(" " not in t for t in ch.tokens)
            words = [t.strip(",.?!:").lower() for t in ch.tokens]
            if ch.kind == "I":
                assert ch.rep and all(lexicon.SYNONYM_TO_CONCEPT.get(words[i]) == ch.concept for i in ch.rep)
                assert sum(w in lexicon.SYNONYM_TO_CONCEPT for w in words) == len(ch.rep)
            else:
                assert not any(w in lexicon.SYNONYM_TO_CONCEPT for w in words)


def test_two_bone_ik_keeps_lengths_and_limits():
    rng = np.random.default_rng(1)
    sh = np.zeros((500, 3))
    target = rng.normal(0, 0.4, (500, 3))
    pole = np.tile([0.0, -1.0, -0.3], (500, 1))
    e, w = two_bone_ik(sh, target, 0.3, 0.25, pole)
    assert np.allclose(np.linalg.norm(e - sh, axis=1), 0.3) and np.allclose(np.linalg.norm(w - e, axis=1), 0.25)
    u, f = sh - e, w - e
    ang = np.degrees(np.arccos((u * f).sum(1) / 0.3 / 0.25))
    assert ang.min() >= ELBOW_MIN_DEG - 1e-6
    reach = np.linalg.norm(target, axis=1)
    ok = (reach > 0.35) & (reach < 0.45)  # comfortably reachable: the wrist lands on the target
    assert np.allclose(w[ok], target[ok], atol=1e-9)


def test_minjerk_profile():
    s = np.linspace(0, 1, 101)
    m = minjerk(s)
    assert m[0] == 0 and m[-1] == 1 and np.all(np.diff(m) >= 0)
    v = np.gradient(m, s)
    assert abs(v.max() - 1.875) < 0.01 and v[0] < 1e-3 and v[-1] < 1e-3


def test_streams_and_ids_are_pure():
    assert stream(3, "a", 1).random() == stream(3, "a", 1).random() != stream(3, "a", 2).random()
    assert token(0, "video", 5) == token(0, "video", 5) != token(1, "video", 5)
    assert len(token(0, "x")) == 11
    assert sample_speaker(0, 4) == sample_speaker(0, 4) != sample_speaker(0, 5)
    idx = [talk_speaker_index(0, i, 0.3) for i in range(50)]
    assert all(j <= i for i, j in enumerate(idx)) and len(set(idx)) < 50


def test_splits_by_speaker():
    spk = [f"s{i}" for i in range(40)]
    s = assign_splits(spk, 0, (0.8, 0.1, 0.1))
    n = {k: sum(v == k for v in s.values()) for k in ("train", "val", "test")}
    assert n == {"train": 32, "val": 4, "test": 4}
    assert set(assign_splits(["a", "b", "c"], 0, (0.8, 0.1, 0.1)).values()) == {"train", "val", "test"}
    assert sorted(assign_splits(["a", "b"], 0, (0.8, 0.1, 0.1)).values()) == ["test", "train"]
    assert assign_splits(["a"], 0, (0.8, 0.1, 0.1)) == {"a": "train"}


def test_mturk_dates_follow_pacific_dst():
    assert mturk_date(1615874582) == "Mon Mar 15 23:03:02 PDT 2021"
    assert mturk_date(1614660534) == "Mon Mar 01 20:48:54 PST 2021"
    assert mturk_date(1636271999).endswith("PDT 2021") and mturk_date(1636275600).endswith("PST 2021")


def test_attention_agreement():
    gold = [{"start": 0.0, "end": 1.0, "type": "Beat"}, {"start": 1.0, "end": 2.0, "type": "Imagistic"}]
    assert agreement(gold, gold) == 1.0
    assert agreement([{"start": 0.0, "end": 2.0, "type": "Beat"}], gold) == pytest.approx(0.5, abs=0.03)
    assert agreement([], gold) == 0.0


def test_phase_durations_of_runs():
    labels = ["rest", "rest", "stroke", "stroke", "stroke", "rest"]
    times = np.array([0.0, 0.1, 0.2, 0.3, 40.0, 40.1])  # a recording pause counts one frame period
    d = phase_durations(labels, times)
    assert d["stroke"] == [pytest.approx(0.3)] and d["rest"] == [pytest.approx(0.2), pytest.approx(0.1)]
