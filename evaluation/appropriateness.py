"""Appropriateness in `tgt eval motion`: does a system's gesture fit what is said, not only move like people do.

- `type_f1_words`: macro-F1 over Beat / Imagistic / No-Gesture of the type a system shows at each word (the plan
  entry that covers the word: ours' own type; random's by the library its gesture came from) against the type of
  the held-out truth's gesture at that word's midpoint. Both conditions (words are matched by their index in the
  utterance, so the TTS timing does not matter).
- `type_f1`: the same frame by frame, in the condition where the clip's own speech drives the system (its frames
  are the truth's frames).
- `type_f1_mismatched`: `type_f1` of each clip's motion against the truth of another clip (the next one, cut to
  the shorter): the GENEA studies' mismatched-speech check made automatic. A system whose motion follows its
  speech scores higher on its own clips than on mismatched ones; one that ignores speech scores about the same.
- `concept_accuracy`: of the truth's imagistic gestures with a concept id (the synthetic truth knows what each
  one depicts), the share where the system's gesture at the gesture's representative word is an imagistic
  library entry cut from a gesture of the same concept. The entry's concept is the synthetic truth's: the entry
  carries it when the library was built from a truth-labelled corpus, else it is looked up in the truth gestures
  of the corpus chain the library was built from (the gesture overlapping the entry most). Decided by concept
  ids, not by a motion classifier: real corpora have no concept ids, and there it is not computed.

The robot baseline's gestures have no type or concept (GestureBot's library): it gets none of these. Pure
functions; `entry_concepts` reads the library's files."""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np

TYPES = ("Beat", "Imagistic", "No-Gesture")
LIBRARY_TYPE = {"imagistic": "Imagistic", "beat": "Beat", "no_gesture": "No-Gesture"}
_PUNCT = re.compile(r"[^\w']+")


def _norm(w: str) -> str:
    return _PUNCT.sub("", str(w).lower())


def shown_type(entry: dict) -> str | None:
    """The type a plan entry shows: its own when it is one of TYPES, else its library's (random); None (robot)."""
    t = entry.get("type")
    return t if t in TYPES else LIBRARY_TYPE.get(str(entry.get("library", "")))


def plan_word_types(plan: list[dict], n_words: int) -> list[str | None]:
    out: list[str | None] = [None] * n_words
    for e in plan:
        a, b = e.get("word_range", (0, 0))
        for i in range(max(0, a), min(b, n_words)):
            out[i] = shown_type(e)
    return out


def plan_frame_types(plan: list[dict], n_frames: int) -> list[str | None]:
    out: list[str | None] = [None] * n_frames
    for e in plan:
        t = shown_type(e)
        for f in range(max(0, int(e["start_frame"])), min(int(e["end_frame"]), n_frames)):
            out[f] = t
    return out


def truth_word_types(words, gestures) -> list[str | None]:
    """The truth's type at each word's midpoint (None where no gesture span covers it)."""
    out = []
    for w in words:
        mid = 0.5 * (w.start + w.end)
        g = next((g for g in gestures if g.start <= mid < g.end), None)
        out.append(g.type if g is not None else None)
    return out


def truth_frame_types(gestures, start: float, n_frames: int, fps: float) -> list[str | None]:
    t = start + np.arange(n_frames) / fps
    out: list[str | None] = [None] * n_frames
    for g in gestures:
        for f in np.flatnonzero((t >= g.start) & (t < g.end)):
            out[int(f)] = g.type
    return out


def confusion(truth: list, shown: list) -> np.ndarray:
    """(3, 4) counts: rows the truth's type (TYPES), columns the shown type (TYPES, then none: no type shown);
    items the truth does not label are left out."""
    c = np.zeros((len(TYPES), len(TYPES) + 1), np.int64)
    for t, s in zip(truth, shown):
        if t in TYPES:
            c[TYPES.index(t), TYPES.index(s) if s in TYPES else len(TYPES)] += 1
    return c


def f1_from_confusion(c: np.ndarray) -> float:
    """Macro-F1 over TYPES (an item shown with no type is a miss of its true class); NaN when nothing is labelled."""
    c = np.asarray(c, float)
    if c.sum() == 0:
        return float("nan")
    tp = np.diag(c[:, :len(TYPES)])
    precision = tp / np.maximum(c[:, :len(TYPES)].sum(0), 1e-12)
    recall = tp / np.maximum(c.sum(1), 1e-12)
    f1 = np.where(precision + recall > 0, 2 * precision * recall / np.maximum(precision + recall, 1e-12), 0.0)
    return float(f1.mean())


def shares_of(c: np.ndarray) -> dict:
    """{"truth": share of each type among the labelled words, "shown": what the system showed there (none: no
    type)} from a word confusion."""
    c = np.asarray(c, float)
    n = max(c.sum(), 1.0)
    return {"truth": dict(zip(TYPES, (c.sum(1) / n).round(4).tolist())),
            "shown": dict(zip(TYPES + ("none",), (c.sum(0) / n).round(4).tolist()))}


def macro_f1(truth: list, shown: list) -> float:
    return f1_from_confusion(confusion(truth, shown))


def concept_hits(plan: list[dict], words, gestures, concepts: dict[str, str]) -> tuple[int, int]:
    """(hits, truth imagistic gestures with a concept) for one clip: the entry at the gesture's representative
    word (the first of the gesture's words whose text is one of its representative words, else its middle word)
    must be an imagistic library entry of the same concept."""
    hits = total = 0
    for g in gestures:
        if g.type != "Imagistic" or not getattr(g, "concept", ""):
            continue
        inside = [i for i, w in enumerate(words) if g.start <= 0.5 * (w.start + w.end) < g.end]
        if not inside:
            continue
        total += 1
        reps = {_norm(x) for x in (g.words or ())}
        i = next((i for i in inside if _norm(words[i].text) in reps), inside[len(inside) // 2])
        e = next((e for e in plan if e.get("word_range", (0, 0))[0] <= i < e.get("word_range", (0, 0))[1]
                  and e.get("library") == "imagistic"), None)
        hits += int(e is not None and concepts.get(str(e.get("entry_id")), "") == g.concept)
    return hits, total


def entry_concepts(libraries_dir) -> dict[str, str]:
    """{imagistic entry id: concept} from the library's entries, else from the truth gestures of the corpus
    chain it was built from; {} when neither knows concepts (a real corpus)."""
    import pandas as pd

    from tgt_dataset.artifacts import read_stage
    from tgt_dataset.corpus import chain_dirs

    lib = Path(libraries_dir)
    f = lib / "imagistic" / "entries.parquet"
    if not f.is_file():
        return {}
    entries = pd.read_parquet(f)
    known = {str(i): str(c) for i, c in zip(entries["id"], entries.get("concept", [""] * len(entries))) if c}
    if len(known) == len(entries):
        return known
    corpus = ((read_stage(lib).get("inputs") or {}).get("corpus") or {}).get("path")
    if not corpus or not Path(corpus).exists():
        return known
    truth = None
    for d in chain_dirs(corpus):
        g = d / "gestures.parquet"
        if g.is_file():
            df = pd.read_parquet(g)
            df = df[(df["type"] == "Imagistic") & (df.get("concept", "").astype(str) != "")] \
                if "concept" in df else df.iloc[:0]
            if len(df):
                truth = df
                break
    if truth is None:
        return known
    by_seg = {s: t for s, t in truth.groupby("segment")}
    for row in entries.itertuples(index=False):
        if str(row.id) in known or row.segment not in by_seg:
            continue
        t = by_seg[row.segment]
        overlap = np.minimum(t["end"], row.end) - np.maximum(t["start"], row.start)
        k = int(np.argmax(overlap.to_numpy()))
        if overlap.iloc[k] > 0:
            known[str(row.id)] = str(t["concept"].iloc[k])
    return known


def clip_counts(segs, plans: list[tuple[list[dict], int]], gestures_of: dict, aligned: bool, fps: float,
                concepts: dict[str, str], n_frames: list[int]) -> dict[str, np.ndarray]:
    """Per-clip counts of one system for evaluation/bootstrap.py: word confusions (clips whose utterance has
    the segment's words), concept hits (when concepts are known), and with aligned speech the frame confusions
    on its own clips and on the next clip's truth (mismatched). {} for a system that shows no type (robot)."""
    if not any(shown_type(e) for plan, _ in plans for e in plan):
        return {}
    empty = np.zeros((len(TYPES), len(TYPES) + 1), np.int64)
    words, concept, frames, mismatched = [], [], [], []
    for i, (seg, (plan, n_words)) in enumerate(zip(segs, plans)):
        gest = gestures_of.get(seg.id, [])
        same = n_words == len(seg.words)  # the TTS may split a text otherwise: then no word is matched
        words.append(confusion(truth_word_types(seg.words, gest), plan_word_types(plan, n_words)) if same
                     else empty)
        concept.append(concept_hits(plan, seg.words, gest, concepts) if same else (0, 0))
        if aligned:
            n = n_frames[i]
            frames.append(confusion(truth_frame_types(gest, seg.start, n, fps), plan_frame_types(plan, n)))
            j = (i + 1) % len(segs)
            m = min(n, n_frames[j])
            other = segs[j]
            mismatched.append(confusion(truth_frame_types(gestures_of.get(other.id, []), other.start, m, fps),
                                        plan_frame_types(plan, m)))
    out = {"type_f1_words": np.asarray(words)}
    if concepts and sum(t for _, t in concept):
        out["concept_accuracy"] = np.asarray(concept, np.int64)
    if aligned and len(segs) > 1:
        out["type_f1"] = np.asarray(frames)
        out["type_f1_mismatched"] = np.asarray(mismatched)
    return out
