"""The lexicon split of the synthetic corpus: `tgt synth lexicon=all|train|heldout|full`."""

import hashlib
import json
import math

import numpy as np
import pytest

from tgt_dataset.errors import TgtError
from tgt_dataset.synth import grammar, lexicon
from tgt_dataset.synth.config import make_config

# sha256 of the default grammar's chunks for seeds 0-19 (4 sentences, p_concept 0.7), computed before the
# lexicon split existed: lexicon=all must draw exactly the same text
DEFAULT_GRAMMAR_SHA = "377b6693b426393396232f814046e41c21f7a28a8d582ab46ce7b721e14c69ae"


def _grammar_sha(lex=None):
    h = hashlib.sha256()
    for s in range(20):
        rng = np.random.default_rng(s)
        chunks = grammar.clip_chunks(rng, 4, 0.7) if lex is None else grammar.clip_chunks(rng, 4, 0.7, lex)
        for ch in chunks:
            h.update(json.dumps([ch.tokens, ch.kind, ch.concept, ch.rep]).encode())
    return h.hexdigest()


def test_default_lexicon_draws_the_text_of_before():
    assert _grammar_sha() == DEFAULT_GRAMMAR_SHA
    assert _grammar_sha("all") == DEFAULT_GRAMMAR_SHA
    assert _grammar_sha("train") != DEFAULT_GRAMMAR_SHA


def test_config_lexicon_key():
    assert make_config().lexicon == "all" and "lexicon" not in make_config().to_json()  # default bytes unchanged
    assert make_config(lexicon="heldout").to_json()["lexicon"] == "heldout"
    with pytest.raises(TgtError, match="lexicon must be one of"):
        make_config(lexicon="test")


def test_rich_lexicon_has_eight_real_words_per_concept_disjoint_from_everything():
    ordinary = lexicon.ordinary_words()
    seen: dict[str, str] = {}
    for c in lexicon.CONCEPTS:
        forms = set().union(*(l.forms() for l in c.lemmas))
        assert len(forms) >= 8, c.name
        if c.pos in ("adj", "noun", "verb") and c.name != "self":
            assert len(c.lemmas) >= 8, c.name
        assert set(c.synonyms) <= forms, c.name  # the core words are part of the rich lexicon
        assert not forms & ordinary, (c.name, forms & ordinary)
        for f in forms:
            assert f.isalpha() and f == f.lower(), f
            assert seen.setdefault(f, c.name) == c.name, f"{f} in {seen[f]} and {c.name}"
        if c.pos == "verb":  # inflections: past and -ing forms for every verb lemma
            assert all(l.form("ing") and l.form("base") for l in c.lemmas), c.name
    assert lexicon.CONCEPT_BY_NAME["fall"].lemmas[0].form("past").word == "fell"
    assert lexicon.CONCEPT_BY_NAME["big"].lemmas[0].form("superlative").word == "biggest"


def test_split_is_disjoint_deterministic_and_half():
    for c in lexicon.CONCEPTS:
        train, heldout = lexicon.split_lemmas(c)
        assert lexicon.split_lemmas(c) == (train, heldout)
        assert train[0] == c.lemmas[0]  # the concept's own word is a training word
        assert len(train) == math.ceil(len(c.lemmas) / 2) and len(heldout) == len(c.lemmas) // 2
        assert sorted(l.lemma for l in train + heldout) == sorted(l.lemma for l in c.lemmas)
        tw, hw = lexicon.concept_words("train")[c.name], lexicon.concept_words("heldout")[c.name]
        assert tw and hw and not tw & hw
        assert tw | hw == lexicon.concept_words("full")[c.name]
    # the split is fixed once: a change of the hash or the order would show here
    names = lambda ls: [l.lemma for l in ls]
    assert names(lexicon.split_lemmas(lexicon.CONCEPT_BY_NAME["big"])[1]) == \
        ["colossal", "immense", "tremendous", "huge", "massive", "giant"]


@pytest.mark.parametrize("lex,other", [("train", "heldout"), ("heldout", "train")])
def test_grammar_uses_only_its_half(lex, other):
    mine, theirs = lexicon.concept_words(lex), lexicon.concept_words(other)
    rng = np.random.default_rng(5)
    used, forms = set(), set()
    for _ in range(300):
        for ch in grammar.clip_chunks(rng, 3, 0.8, lex):
            words = [t.strip(",.?!:").lower() for t in ch.tokens]
            if ch.kind == "I":
                assert ch.rep and all(words[i] in mine[ch.concept] for i in ch.rep), ch
                assert not any(words[i] in theirs[ch.concept] for i in ch.rep)
                assert sum(w in lexicon.SYNONYM_TO_CONCEPT for w in words) == len(ch.rep), ch
                used.update(words[i] for i in ch.rep)
            else:
                assert not any(w in lexicon.SYNONYM_TO_CONCEPT for w in words), ch
            forms.update(words)
    base = {l.lemma for c in lexicon.CONCEPTS for l in lexicon.lexicon_lemmas(c, lex)}
    assert len(used) > 100 and used - base  # inflected forms occur, not only base forms


def test_a_bad_lexicon_file_fails_in_one_line_naming_it(tmp_path):
    p = tmp_path / "lex.json"
    p.write_text(json.dumps({"concepts": [{"name": "big", "pos": "adj", "core": "big",
                                           "words": ["big bigger", "huge"]}]}))
    with pytest.raises(TgtError, match=r"lex\.json: concept big: adj entry 'big bigger'"):
        lexicon.load_concepts(p)
    p.write_text("{not json")
    with pytest.raises(TgtError, match=r"lex\.json: cannot read"):
        lexicon.load_concepts(p)


def test_ordinary_new_table_is_real_disjoint_and_keeps_articles():
    table = lexicon.ORDINARY_NEW
    ordinary, concept = lexicon.ordinary_words(), set(lexicon.SYNONYM_TO_CONCEPT)
    assert len(table) >= 150 and len(set(table.values())) == len(table)  # one new word each
    assert set(table) <= ordinary
    assert not set(table.values()) & ordinary and not set(table.values()) & concept
    assert all(v.isalpha() and v == v.lower() for v in table.values())
    for w in lexicon.NOUNS + lexicon.ADJECTIVES:  # "a"/"an" was chosen for the old word
        assert (w[0] in "aeiou") == (table[w][0] in "aeiou"), w
    # words that also occur in fillers or the grammar's fixed phrases stay
    assert not {"imagine", "move", "we", "really", "the"} & set(table)


@pytest.mark.parametrize("lex", ["all", "heldout"])
def test_ordinary_new_changes_only_content_words_and_draws_the_same(lex):
    for seed in range(8):
        shared = grammar.clip_chunks(np.random.default_rng(seed), 4, 0.7, lex)
        new = grammar.clip_chunks(np.random.default_rng(seed), 4, 0.7, lex, "new")
        assert [(c.kind, c.concept, c.rep, len(c.tokens)) for c in shared] == \
               [(c.kind, c.concept, c.rep, len(c.tokens)) for c in new]
        changed = 0
        for a, b in zip(shared, new):
            for i, (x, y) in enumerate(zip(a.tokens, b.tokens)):
                core = x.rstrip(",.:?!").lower()
                if a.kind == "F" or i in a.rep or core not in lexicon.ORDINARY_NEW:
                    assert x == y
                else:
                    changed += 1
                    assert y.lower().rstrip(",.:?!") == lexicon.ORDINARY_NEW[core]
                    assert y[0].isupper() == x[0].isupper() and y[len(y.rstrip(",.:?!")):] == x[len(x.rstrip(",.:?!")):]
        assert changed > 0
    with pytest.raises(TgtError, match="ordinary must be one of"):
        make_config(ordinary="fresh")
    assert "ordinary" not in make_config().to_json() and make_config(ordinary="new").to_json()["ordinary"] == "new"


def test_a_talk_made_with_ordinary_new_says_the_new_words():
    """Through the whole talk (grammar, TTS word timings, gesture plans): no shared content word is spoken, the
    concept words are its ordinary=shared twin's, and every representative word is a concept word. (The gesture
    spans themselves may differ: the new words take other times to say.)"""
    from tgt_dataset.synth.talk import gesture_rows, generate_talk, word_rows

    twin, new = (generate_talk(0, make_config(talks=1, clips_per_talk=2, seed=4, lexicon="heldout", ordinary=o))
                 for o in ("shared", "new"))
    words = [r["text"].strip(",.:?!").lower() for r in word_rows(new)]
    shared = [r["text"].strip(",.:?!").lower() for r in word_rows(twin)]
    assert len(words) == len(shared)
    assert set(words) & set(lexicon.ORDINARY_NEW.values())
    assert not set(words) & set(lexicon.ORDINARY_NEW)
    assert [r["concept"] for r in word_rows(new)] == [r["concept"] for r in word_rows(twin)]
    reps = [w.strip(",.:?!").lower() for r in gesture_rows(new) for w in r["words"]]
    assert reps and all(w in lexicon.SYNONYM_TO_CONCEPT for w in reps)
