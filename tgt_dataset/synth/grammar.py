"""A small sentence grammar over the lexicon. A sentence is a list of chunks (phrases); each chunk has a kind
that says what a speaker tends to do with it:

  F  function words and fillers ("So,", "you know") -> mostly No-Gesture
  C  ordinary content ("we really need the data")   -> mostly Beat
  I  a phrase around one imagistic concept word      -> mostly Imagistic, with the concept word(s) as the
     representative words (the TED Gesture-Type `remark`)

The tokens are what the TTS speaks (capitals and punctuation included); word timings come back one per token.

`lexicon` picks the concept words: `all` (the default) the core synonyms with the original clause patterns (the
random draws, and so the corpora, are those of before the lexicon split); `train`, `heldout` or `full` a half
(or all) of the rich lexicon, with inflected forms ("bigger", "the biggest", "rose", "are spinning", "circles")
and phrase variants ("to the west", "in unison"). Ordinary words are the same in every lexicon.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from . import lexicon as L


@dataclass
class Chunk:
    tokens: list[str]
    kind: str  # "F" | "C" | "I"
    concept: str = ""
    rep: list[int] = field(default_factory=list)  # indices into tokens of the representative (concept) words


def _pick(rng: np.random.Generator, seq):
    return seq[int(rng.integers(len(seq)))]


def _toks(entry: str) -> list[str]:
    return entry.replace("_", " ").split()


def _subject(rng) -> list[str]:
    return _toks(_pick(rng, L.SUBJECTS_PL))


def _np(rng, plural=False) -> list[str]:
    if plural:
        return ["the", _pick(rng, L.NOUNS_PL)] if rng.random() < 0.5 else [_pick(rng, L.NOUNS_PL)]
    det = _pick(rng, L.DETERMINERS)
    noun = _pick(rng, L.NOUNS)
    if rng.random() < 0.3:
        adj = _pick(rng, L.ADJECTIVES)
        if det == "a" and adj[0] in "aeiou":
            det = "an"
        return [det, adj, noun]
    if det == "a" and noun[0] in "aeiou":
        det = "an"
    return [det, noun]


def content_chunk(rng) -> Chunk:
    r = rng.random()
    if r < 0.3:
        subj = _subject(rng)
        adv = [_pick(rng, L.ADVERBS)] if rng.random() < 0.5 else []
        t = subj + adv + [_pick(rng, L.VERBS_TR)] + _np(rng)
    elif r < 0.5:
        adj = _pick(rng, L.ADJECTIVES)
        t = ["this", "is", "an" if adj[0] in "aeiou" else "a", adj, _pick(rng, L.NOUNS)]
    elif r < 0.7:
        t = ["the", _pick(rng, L.NOUNS_PL), _pick(rng, L.AUX), _pick(rng, L.VERBS_IN)] + _toks(_pick(rng, L.TAILS))
    elif r < 0.85:
        t = ["that's", "why", "we", _pick(rng, L.VERBS_TR)] + _np(rng, plural=True)
    else:
        t = _toks(_pick(rng, L.SUBJECTS_SG)) + [_pick(rng, L.ADVERBS), "wanted", "to", _pick(rng, L.VERBS_TR)]
        t += _np(rng)
    return Chunk(t, "C")


def filler_chunk(rng) -> Chunk:
    if rng.random() < 0.8:
        return Chunk(_toks(_pick(rng, L.OPENERS)), "F")
    return Chunk(_pick(rng, (["I", "think"], ["you", "see,"], ["in", "a", "way,"], ["believe", "me,"])), "F")


def _syn(rng, concept: L.Concept) -> str:
    return _pick(rng, concept.synonyms)


def _an(word: str) -> str:
    return "an" if word[0] in "aeiou" else "a"


def _form(rng, lemma: L.Lemma, weights: dict[str, float]) -> L.Phrase:
    """One of the lemma's forms, drawn with `weights` among those it has (the base form when none)."""
    names = [n for n in weights if lemma.form(n) is not None]
    if not names:
        return lemma.phrases[0]
    p = np.array([weights[n] for n in names], float)
    return lemma.form(names[int(rng.choice(len(names), p=p / p.sum()))])


def rich_concept_clause(rng, concept: L.Concept, lemmas: tuple[L.Lemma, ...]) -> list[Chunk]:
    """One clause mentioning `concept` with a word of `lemmas` (a lexicon half), as chunks; exactly one I chunk."""
    lemma = _pick(rng, lemmas)
    name, pos = concept.name, concept.pos
    if concept.phrase_format:  # directions and self: a phrase variant after a lead
        ph = _pick(rng, lemma.phrases)
        if name == "self":
            lead = Chunk(list(_pick(rng, (("I", "told"), ("it", "touched"), ("I", "asked")))), "C")
        else:
            verb = _pick(rng, L.MOTION_VERBS)
            lead = Chunk((["it"] if verb.endswith("s") else _subject(rng)) + [verb], "C")
        return [lead, Chunk(list(ph.tokens), "I", name, [ph.rep])]
    if pos == "adj":
        ph = _form(rng, lemma, {"base": 0.6, "comparative": 0.2, "superlative": 0.2})
        w = ph.word
        if name == "many":
            i = Chunk(["so", w, _pick(rng, L.NOUNS_PL)] if w == "many" else [w, _pick(rng, L.NOUNS_PL)], "I",
                      name, [1 if w == "many" else 0])
            return [Chunk(_subject(rng) + ["met"], "C"), i]
        if rng.random() < 0.5:  # predicative: "the problem was | enormous" / "| the biggest"
            words = (["the", w] if ph.form == "superlative" else ["really", w] if rng.random() < 0.4 else [w])
            return [Chunk(["the", _pick(rng, L.NOUNS), "was"], "C"), Chunk(words, "I", name, [-1])]
        det = "the" if ph.form == "superlative" else _an(w)
        lead = Chunk(_subject(rng) + [_pick(rng, L.VERBS_TR)], "C")
        return [lead, Chunk([det, w, _pick(rng, L.NOUNS)], "I", name, [1])]
    if pos == "noun":
        ph = _form(rng, lemma, {"singular": 0.7, "plural": 0.3})
        w = ph.word
        if ph.form == "plural":
            det = _pick(rng, ("the", "these", "two", "some"))
        else:
            det = _pick(rng, ("a", "the", "this", "one"))
            det = _an(w) if det == "a" else det
        if rng.random() < 0.6:
            lead = Chunk(_subject(rng) + [_pick(rng, L.VERBS_TR)], "C")
        else:
            lead = Chunk(_pick(rng, (["it", "is", "like"], ["imagine"])), "F")
        return [lead, Chunk([det, w], "I", name, [1])]
    # verbs: the lead decides the form ("can | push", "| pushed", "are | pushing", "have | pushed")
    r = rng.random()
    aux, form = (([_pick(rng, L.AUX)], "base") if r < 0.4 else ([], "base") if r < 0.55 else ([], "past")
                 if r < 0.8 else (["are"], "ing") if r < 0.92 else (["have"], "participle"))
    ph = lemma.form(form) or lemma.form("base")
    if concept.transitive:
        lead = Chunk(_subject(rng) + aux, "C")
        return [lead, Chunk([ph.word] + _np(rng), "I", name, [0])]
    lead = Chunk(["the", _pick(rng, L.NOUNS_PL)] + aux, "C")
    out = [lead, Chunk([ph.word], "I", name, [0])]
    if rng.random() < 0.4:
        out.append(Chunk(_toks(_pick(rng, L.TAILS)), "C"))
    return out


def concept_clause(rng, concept: L.Concept, lexicon: str = "all") -> list[Chunk]:
    """One clause mentioning `concept`, as chunks; exactly one I chunk."""
    if lexicon != "all":
        return rich_concept_clause(rng, concept, L.lexicon_lemmas(concept, lexicon))
    s = _syn(rng, concept)
    pos = concept.pos
    if concept.name == "self":
        lead = Chunk(_pick(rng, (["I", "told"], ["it", "touched"], ["I", "asked"])), "C")
        words = ["myself"] if s == "myself" else ["my", "heart"]
        return [lead, Chunk(words, "I", concept.name, [len(words) - 1])]
    if pos == "adj":
        if concept.name == "many":
            i = Chunk(["so", s, _pick(rng, L.NOUNS_PL)] if s == "many" else [s, _pick(rng, L.NOUNS_PL)], "I",
                      concept.name, [1 if s == "many" else 0])
            return [Chunk(_subject(rng) + ["met"], "C"), i]
        if rng.random() < 0.5:  # predicative: "the problem was | enormous"
            words = ["really", s] if rng.random() < 0.4 else [s]
            return [Chunk(["the", _pick(rng, L.NOUNS), "was"], "C"), Chunk(words, "I", concept.name, [-1])]
        det = "an" if s[0] in "aeiou" else "a"
        lead = Chunk(_subject(rng) + [_pick(rng, L.VERBS_TR)], "C")
        return [lead, Chunk([det, s, _pick(rng, L.NOUNS)], "I", concept.name, [1])]
    if pos == "noun":
        det = _pick(rng, ("a", "the", "this", "one"))
        if rng.random() < 0.6:
            lead = Chunk(_subject(rng) + [_pick(rng, L.VERBS_TR)], "C")
        else:
            lead = Chunk(_pick(rng, (["it", "is", "like"], ["imagine"])), "F")
        return [lead, Chunk([det, s], "I", concept.name, [1])]
    if pos == "verb":
        if concept.transitive:
            lead = Chunk(_subject(rng) + [_pick(rng, L.AUX)], "C")
            return [lead, Chunk([s] + _np(rng), "I", concept.name, [0])]
        lead = Chunk(["the", _pick(rng, L.NOUNS_PL)] + ([_pick(rng, L.AUX)] if rng.random() < 0.6 else []), "C")
        out = [lead, Chunk([s], "I", concept.name, [0])]
        if rng.random() < 0.4:
            out.append(Chunk(_toks(_pick(rng, L.TAILS)), "C"))
        return out
    # direction
    if concept.name in ("left", "right"):
        lead = Chunk(_subject(rng) + [_pick(rng, ("moved", "turned", "looked", "went"))], "C")
        return [lead, Chunk(["to", "the", s], "I", concept.name, [2])]
    verb = _pick(rng, L.MOTION_VERBS)
    subj = ["it"] if verb.endswith("s") else _subject(rng)
    return [Chunk(subj + [verb], "C"), Chunk([s], "I", concept.name, [0])]


def new_ordinary_words(chunks: list[Chunk]) -> None:
    """ordinary=new: every ordinary content word of the content and concept chunks (never a representative word,
    never a filler chunk's) replaced in place by its counterpart in lexicon.ORDINARY_NEW; trailing punctuation
    is kept. It draws nothing, so the text differs from its ordinary=shared twin's in these words only (the
    speech timings, and so the gestures, differ with them)."""
    for c in chunks:
        if c.kind == "F":
            continue
        rep = {r % len(c.tokens) for r in c.rep}
        for i, t in enumerate(c.tokens):
            core = t.rstrip(",.:?!")
            if i not in rep and core in L.ORDINARY_NEW:
                c.tokens[i] = L.ORDINARY_NEW[core] + t[len(core):]


def sentence(rng, p_concept: float, lexicon: str = "all", ordinary: str = "shared") -> list[Chunk]:
    """One sentence as chunks; capitalised and punctuated."""
    if rng.random() < 0.1:
        chunks = [Chunk(_pick(rng, L.FILLER_SENTENCES).split(), "F")]
    else:
        chunks = [filler_chunk(rng)] if rng.random() < 0.45 else []
        if rng.random() < p_concept:
            concept = L.CONCEPTS[int(rng.integers(len(L.CONCEPTS)))]
            if rng.random() < 0.3:
                chunks.append(content_chunk(rng))
                chunks[-1].tokens[-1] += ","
                chunks.append(Chunk(["and"], "F"))
            chunks += concept_clause(rng, concept, lexicon)
        else:
            chunks.append(content_chunk(rng))
            if rng.random() < 0.4:
                chunks.append(Chunk(["and"] if rng.random() < 0.5 else ["because"], "F"))
                chunks.append(content_chunk(rng))
        if rng.random() < 0.2:
            chunks.append(Chunk(_toks(_pick(rng, L.TAILS)), "C"))
    if ordinary == "new":
        new_ordinary_words(chunks)
    first = chunks[0].tokens
    first[0] = first[0][0].upper() + first[0][1:]
    last = chunks[-1].tokens
    if last[-1][-1] not in ".?!:":
        last[-1] = last[-1].rstrip(",") + ("?" if rng.random() < 0.08 else ".")
    elif last[-1].endswith(":"):
        last[-1] = last[-1][:-1] + "."
    return chunks


def clip_chunks(rng, n_sentences: int, p_concept: float, lexicon: str = "all",
                ordinary: str = "shared") -> list[Chunk]:
    out: list[Chunk] = []
    for _ in range(n_sentences):
        out += sentence(rng, p_concept, lexicon, ordinary)
    for c in out:  # normalise negative rep indices
        c.rep = [i % len(c.tokens) for i in c.rep]
    return out
