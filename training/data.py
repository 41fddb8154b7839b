"""Per-word training examples from an annotated corpus, their splits, and the word selector's targets.

A text is one corpus segment (a clip's transcript). A word's type is the type of the gesture span that
contains the word's midpoint; a word in no span is unlabelled (IGNORE: kept as context, left out of the loss
and the metrics), because the annotators label spans and No-Gesture is a label of its own (see
docs/decisions/text-models.md). `uncovered="no_gesture"` labels such words No-Gesture instead."""

from __future__ import annotations

import logging
from dataclasses import dataclass, replace

import numpy as np

from tgt_dataset.errors import TgtError
from tgt_dataset.records import GESTURE_TYPES, GestureAnnotation, WordTiming

log = logging.getLogger(__name__)

LABELS = tuple(GESTURE_TYPES)  # Beat, Imagistic, No-Gesture: index = class id
LABEL_ID = {name: i for i, name in enumerate(LABELS)}
IGNORE = -100  # torch's cross-entropy ignore_index
SPLITS = ("train", "val", "test")
_SPLIT_ALIASES = {"train": "train", "training": "train", "val": "val", "valid": "val", "validation": "val",
                  "dev": "val", "test": "test", "eval": "test"}


@dataclass(frozen=True)
class TextExample:
    """One text with per-word labels (class ids, IGNORE where unlabelled) and its representative words."""

    id: str
    video: str
    speaker: str
    split: str
    words: tuple[str, ...]
    labels: tuple[int, ...]
    remark: tuple[str, ...] = ()  # representative words of its Imagistic gestures, in time order
    start: float = 0.0  # segment start in the video (orders texts within a video)

    def __post_init__(self):
        if len(self.words) != len(self.labels):
            raise TgtError(f"text {self.id}: {len(self.words)} words but {len(self.labels)} labels")


def word_key(word: str) -> str:
    """How a word is compared with the training vocabulary: lower-cased, surrounding punctuation removed."""
    return word.lower().strip(".,:;?!\"'()[]")


def vocabulary(texts: list[TextExample]) -> set[str]:
    """The word keys of texts (the training vocabulary when texts are the training texts)."""
    return {word_key(w) for e in texts for w in e.words}


def unseen_masks(texts: list[TextExample], seen: set[str]) -> list[np.ndarray]:
    """Per text, True for the words whose key is not in `seen` (words never met in training)."""
    return [np.array([word_key(w) not in seen for w in e.words], bool) for e in texts]


def word_labels(words: list[WordTiming], gestures: list[GestureAnnotation], uncovered: str = "ignore") -> list[int]:
    """Class id per word: the type of the span holding the word's midpoint (the shortest one where spans
    overlap, i.e. the more specific annotation); IGNORE or No-Gesture for words in no span."""
    if uncovered not in ("ignore", "no_gesture"):
        raise TgtError(f"uncovered={uncovered!r}; expected ignore or no_gesture")
    default = IGNORE if uncovered == "ignore" else LABEL_ID["No-Gesture"]
    spans = sorted(gestures, key=lambda g: (g.end - g.start, g.start))
    out = []
    for w in words:
        mid = 0.5 * (w.start + w.end)
        hit = next((g for g in spans if g.start <= mid < g.end or (g.start == g.end == mid)), None)
        out.append(default if hit is None else LABEL_ID[hit.type])
    return out


def examples_from_corpus(corpus, sources: list[str] | None = None, uncovered: str = "ignore") -> list[TextExample]:
    """One TextExample per segment with words. `sources` keeps gestures whose source starts with one of them."""
    gestures: dict[str, list[GestureAnnotation]] = {}
    for g in corpus.gestures():
        if sources and not any(g.source.startswith(s) for s in sources):
            continue
        gestures.setdefault(g.segment, []).append(g)
    if not gestures:
        what = f" from sources {sources}" if sources else ""
        raise TgtError(f"{corpus.path}: no gesture annotations{what}; train on an annotated corpus "
                       "(`tgt annotate aggregate`, or the synthetic corpus's ground truth)")
    out = []
    for seg in corpus.segments():
        if not seg.words:
            continue
        gs = sorted(gestures.get(seg.id, []), key=lambda g: g.start)
        split = _SPLIT_ALIASES.get(str(seg.split).lower(), str(seg.split).lower())
        remark = tuple(w for g in gs if g.type == "Imagistic" for w in g.words)
        out.append(TextExample(id=seg.id, video=seg.video, speaker=seg.speaker, split=split,
                               words=tuple(w.text for w in seg.words),
                               labels=tuple(word_labels(list(seg.words), gs, uncovered)), remark=remark,
                               start=float(seg.start)))
    if not any(l != IGNORE for e in out for l in e.labels):
        raise TgtError(f"{corpus.path}: no word falls inside a gesture span; nothing to learn from")
    return out


# -- splits -----------------------------------------------------------------------------------------------
def group_split(examples: list[TextExample], by: str, targets: dict[str, float], seed: int) -> list[TextExample]:
    """Assign whole groups (videos or speakers; "text" = each text alone) to splits: groups in a seeded random
    order fill test, then val, up to their target number of texts; the rest is train."""
    if by not in ("video", "speaker", "text"):
        raise TgtError(f"split by {by!r}; expected video, speaker or text")
    key = {"video": lambda e: e.video, "speaker": lambda e: e.speaker, "text": lambda e: e.id}[by]
    groups: dict[str, list[int]] = {}
    for i, e in enumerate(examples):
        groups.setdefault(key(e), []).append(i)
    names = sorted(groups)
    order = np.random.default_rng(seed).permutation(len(names))
    assign, filled = {}, {"test": 0, "val": 0}
    for gi in order:
        name = names[gi]
        split = next((s for s in ("test", "val") if filled[s] < targets.get(s, 0)), "train")
        if split != "train":
            filled[split] += len(groups[name])
        assign[name] = split
    return [replace(e, split=assign[key(e)]) for e in examples]


def assign_splits(examples: list[TextExample], by: str = "auto", fractions=(0.8, 0.1, 0.1),
                  seed: int = 0) -> list[TextExample]:
    """`field`: keep each segment's split (set by video or speaker when the corpus was made); `auto`: the field
    when it names a train and a test or val split, else by video; `video`/`speaker`/`text`: re-split with seed."""
    if by == "auto":
        present = {e.split for e in examples}
        by = "field" if "train" in present and present & {"val", "test"} else "video"
    if by == "field":
        bad = sorted({e.split for e in examples} - set(SPLITS))
        if bad:
            raise TgtError(f"segment split {bad[0]!r} is not one of {SPLITS}; use split.by=video")
        return list(examples)
    n = len(examples)
    f = np.asarray(fractions, float)
    if f.shape != (3,) or (f < 0).any() or f.sum() <= 0:
        raise TgtError(f"split fractions {list(fractions)}: expected three non-negative numbers (train, val, test)")
    f = f / f.sum()
    return group_split(examples, by, {"val": f[1] * n, "test": f[2] * n}, seed)


def paper_split(examples: list[TextExample], sizes=(1000, 112, 279), by: str = "video",
                seed: int = 0) -> list[TextExample]:
    """The word selector's split: test and val get the paper's numbers of texts (279 and 112) when there are at
    least sum(sizes) texts, otherwise the same proportions; whole videos, so counts are met to within a video."""
    n = len(examples)
    sizes = np.asarray(sizes, float)
    scale = 1.0 if n >= sizes.sum() else n / sizes.sum()
    return group_split(examples, by, {"val": sizes[1] * scale, "test": sizes[2] * scale}, seed)


def split_counts(examples: list[TextExample]) -> dict[str, int]:
    return {s: sum(e.split == s for e in examples) for s in SPLITS}


# -- word selector targets --------------------------------------------------------------------------------
def remark_token_targets(text_tokens: list[int], remark_tokens: list[int]) -> list[int]:
    """The authors' per-token targets: walk the text's tokens; a token equal to the next remaining remark
    token is 1 (and the remark advances), every other token is 0. Special tokens are never in remark, so a
    [CLS]/[SEP] in text_tokens is 0."""
    out, k = [], 0
    for t in text_tokens:
        if k < len(remark_tokens) and t == remark_tokens[k]:
            out.append(1)
            k += 1
        else:
            out.append(0)
    return out


def selector_targets(word_tokens: list[list[int]], remark_word_tokens: list[list[int]]) -> tuple[list[list[int]], int]:
    """Per-token targets for a text given as per-word token lists -> (targets per word's tokens, dropped).

    One fix over the plain walk: remark tokens that occur nowhere in the rest of the text are dropped first
    (annotator typos, words outside the clip), since a single unmatched token would block every later one."""
    flat = [t for w in word_tokens for t in w]
    remark, dropped, pos = [], 0, 0
    for t in (t for w in remark_word_tokens for t in w):
        try:
            pos = flat.index(t, pos) + 1
            remark.append(t)
        except ValueError:
            dropped += 1
    tflat = remark_token_targets(flat, remark)
    out, i = [], 0
    for w in word_tokens:
        out.append(tflat[i:i + len(w)])
        i += len(w)
    return out, dropped


def word_targets(token_targets: list[list[int]]) -> list[int]:
    """A word is a representative word when any of its sub-tokens is (the per-word view of the targets)."""
    return [int(any(t)) for t in token_targets]
