"""Which corpus segments an artifact has seen, written as `segments.json` by every stage that learns from a
corpus (libraries, text models, FGD autoencoder), so that an evaluation can refuse one that saw what it scores.

A segment is known by a fingerprint of its id and its transcript, `sha1(id + "\\n" + text)[:16]`: the same clip
keeps both through synth -> ingest -> lift -> annotate, while two synthetic corpora of different seeds reuse ids
but not texts. Shared here because training and library_build exchange artifacts, not code."""

from __future__ import annotations

import hashlib

SEGMENTS_FILE = "segments.json"


def fingerprint(segment_id: str, text: str) -> str:
    return hashlib.sha1(f"{segment_id}\n{' '.join(str(text).split())}".encode()).hexdigest()[:16]


def segment_record(corpus_path, id_text: dict[str, str], split: str) -> dict:
    """{"corpus", "split", "segments": [ids], "keys": [fingerprints]} for the given {segment id: transcript}."""
    ids = sorted(str(i) for i in id_text)
    return {"corpus": str(corpus_path), "split": split, "segments": ids,
            "keys": [fingerprint(i, id_text[i]) for i in ids]}
