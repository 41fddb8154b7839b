"""Which corpus segments an artifact has seen, and the check that an evaluation sees none of them.

A segment is known by a fingerprint of its id *and* its transcript (`sha1(id + "\\n" + text)`): the same clip
keeps both through synth -> ingest -> lift -> annotate, so libraries cut from the lifted corpus and the true 3D
of the synthetic corpus name the same segment; two synthetic corpora of different seeds reuse ids but not texts.

Libraries and the FGD autoencoder write `segments.json` ({"corpus", "split", "segments": [ids], "keys":
[fingerprints]}) when they are built. The classifier and the word selector record their training corpus and data
settings in `training_args.json`; the segments they trained and validated on are recomputed from them with the
training code's own split functions (deterministic given the seed)."""

from __future__ import annotations

import hashlib
import json
from pathlib import Path

from tgt_dataset.errors import InputError

SEGMENTS_FILE = "segments.json"
SPLITS = ("train", "val", "test")


def fingerprint(segment_id: str, text: str) -> str:
    return hashlib.sha1(f"{segment_id}\n{' '.join(str(text).split())}".encode()).hexdigest()[:16]


def corpus_split_ids(corpus, split: str) -> list[str]:
    """Segment ids of one split of an open corpus ("all": every segment)."""
    df = corpus.segments_df
    if split == "all":
        return [str(s) for s in df["id"]]
    return [str(s) for s in df.loc[df["split"].astype(str) == split, "id"]]


def resolve_split(corpus, split: str | None) -> str:
    """`auto`/None: `train` when the corpus has a train split (and another split beside it), else `all`."""
    from tgt_dataset.errors import TgtError

    present = set(corpus.segments_df["split"].astype(str))
    if split in (None, "", "auto"):
        return "train" if "train" in present and len(present) > 1 else "all"
    if split != "all" and split not in SPLITS:
        raise TgtError(f"split={split!r}; expected auto, all, train, val or test")
    if split != "all" and split not in present:
        raise TgtError(f"{corpus.path}: no segment in split {split!r} (splits: {', '.join(sorted(present))})")
    return split


def segment_record(corpus, ids, split: str) -> dict:
    text = dict(zip(corpus.segments_df["id"].astype(str), corpus.segments_df["text"].astype(str)))
    ids = sorted(set(str(i) for i in ids))
    return {"corpus": str(corpus.path), "split": split, "segments": ids,
            "keys": [fingerprint(i, text.get(i, "")) for i in ids]}


def corpus_keys(corpus, ids) -> dict[str, str]:
    """{fingerprint: segment id} of the given segments of an open corpus."""
    text = dict(zip(corpus.segments_df["id"].astype(str), corpus.segments_df["text"].astype(str)))
    return {fingerprint(str(i), text.get(str(i), "")): str(i) for i in ids}


def _read_record(path: Path) -> set[str] | None:
    f = path / SEGMENTS_FILE
    if not f.is_file():
        return None
    try:
        return set(json.loads(f.read_text())["keys"])
    except (ValueError, KeyError, TypeError) as e:
        raise InputError(f, f"unreadable segment record ({e})")


def _text_model_keys(path: Path) -> set[str] | None:
    """Train and validation segments of a classifier / word selector, recomputed from training_args.json."""
    f = path / "training_args.json"
    if not f.is_file():
        return None
    args = json.loads(f.read_text())
    from training.train import DataSettings, classifier_splits, load_examples
    from training.selector import selector_examples, selector_splits

    corpus = Path(args["corpus"])
    if not corpus.exists():
        raise InputError(path, f"cannot tell which segments it was trained on: its training corpus {corpus} is "
                         "gone")
    d = dict(args.get("data") or {})
    for k in ("sources", "fractions", "sizes"):
        if k in d:
            d[k] = tuple(d[k])
    data = DataSettings(**{k: v for k, v in d.items() if k in DataSettings.__dataclass_fields__})
    examples = load_examples(corpus, data)
    if args.get("task") == "imagistic_word_selection":
        examples = selector_splits(selector_examples(examples, args.get("texts", "with_remark")), data)
    else:
        examples = classifier_splits(examples, data)
    return {fingerprint(e.id, " ".join(e.words)) for e in examples if e.split in ("train", "val")}


def seen_keys(path, kind: str) -> set[str]:
    """Fingerprints of the segments an artifact was built / trained / validated on."""
    path = Path(path)
    keys = _read_record(path)
    if keys is None and kind in ("classifier", "word_selector"):
        keys = _text_model_keys(path)
    if keys is None and kind == "fgd_ae":
        keys = _fgd_keys(path)
    if keys is None:
        raise InputError(path, f"the {kind.replace('_', ' ')} records no {SEGMENTS_FILE}: cannot tell which segments "
                         "it has seen; rebuild it with this version")
    return keys


def _fgd_keys(path: Path) -> set[str] | None:
    """An FGD autoencoder from before segments.json: its training corpus's train split (all when it has none)."""
    from tgt_dataset.artifacts import read_stage
    from tgt_dataset.corpus import read_corpus

    try:
        corpus_path = read_stage(path)["inputs"]["corpus"]["path"]
    except (KeyError, TypeError, OSError, ValueError):
        return None
    if not Path(corpus_path).exists():
        return None
    c = read_corpus(corpus_path)
    split = "train" if (c.segments_df["split"] == "train").any() else "all"
    return set(corpus_keys(c, corpus_split_ids(c, split)))


def check_held_out(corpus, evaluated_ids, artifacts: dict[str, tuple[str, str | Path | None]]) -> dict:
    """Refuse (InputError naming the artifact) when an artifact has seen an evaluated segment.

    artifacts: {label: (kind, path)}; a None path is skipped. -> {label: number of seen segments} for the record."""
    evaluated = corpus_keys(corpus, evaluated_ids)
    out = {}
    for label, (kind, path) in artifacts.items():
        if not path or not Path(path).exists():
            continue
        seen = seen_keys(path, kind)
        leaked = sorted(evaluated[k] for k in set(evaluated) & seen)
        if leaked:
            raise InputError(path, f"the provenance of the {label.replace('_', ' ')} holds {len(leaked)} of the "
                             f"{len(evaluated)} evaluated segments (e.g. {leaked[0]}): it has seen them; evaluate "
                             "on held-out segments (another corpus, or a split it was not built from)")
        out[label] = len(seen)
    return out
