"""`tgt validate DIR`: check an artifact and list every problem with its record."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from .artifacts import load_npz, read_stage
from .errors import TgtError
from .provenance import sha256_file


def validate_artifact(path) -> list[str]:
    """Every problem found, one line each (empty when the artifact is sound)."""
    from .corpus import Corpus, pose_from_arrays

    path = Path(path)
    problems: list[str] = []
    try:
        stage = read_stage(path)
    except TgtError as e:
        return [str(e)]
    for rel, digest in stage.get("files", {}).items():
        f = path / rel
        if not f.is_file():
            problems.append(f"{f}: listed in _stage.json but missing")
        elif sha256_file(f) != digest:
            problems.append(f"{f}: checksum differs from _stage.json (file changed since the stage wrote it)")
    if (path / "segments.parquet").exists():
        try:
            corpus = Corpus(path)
        except TgtError as e:
            problems.append(str(e))
            return problems
        problems += _corpus_problems(corpus, pose_from_arrays)
    return problems


def _corpus_problems(corpus, pose_from_arrays) -> list[str]:
    out = []
    words = corpus.words_df
    for sid in corpus.segment_ids:
        seg = corpus.segment(sid)
        for i, w in enumerate(seg.words):
            if w.start < seg.start - 0.5 or w.end > seg.end + 0.5:
                out.append(f"{corpus.path}/words.parquet: segment {sid!r} word {i} ({w.text!r}) at "
                           f"{w.start:.2f}-{w.end:.2f}s lies outside the segment {seg.start:.2f}-{seg.end:.2f}s")
        if not corpus.has_poses(sid):
            continue
        f = corpus.path / corpus.segments_df.set_index("id").loc[sid, "pose_file"]
        try:
            arrays = load_npz(f)
            for stream in sorted({k.split("__")[0] for k in arrays}):
                seq = pose_from_arrays(arrays, stream, f)
                n_exp = seg.duration * seq.fps
                if abs(seq.n_frames - n_exp) > max(2, 0.02 * n_exp):
                    out.append(f"{f}: stream {stream!r} has {seq.n_frames} frames, expected about "
                               f"{n_exp:.0f} for {seg.duration:.2f}s at {seq.fps} fps")
                finite = np.isfinite(seq.positions) | np.isnan(seq.positions)
                if not finite.all():
                    out.append(f"{f}: stream {stream!r} has infinite values")
                allnan = np.isnan(seq.positions).all(axis=(1, 2))
                if allnan.all():
                    out.append(f"{f}: stream {stream!r} has no observed joint in any frame")
        except TgtError as e:
            out.append(str(e))
    g = corpus.gestures_df
    for i, r in enumerate(g.itertuples(index=False)):
        seg = corpus.segment(r.segment)
        if r.start < seg.start - 1e-6 or r.end > seg.end + 1e-6:
            out.append(f"{corpus.path}/gestures.parquet: record {i}: gesture {r.id!r} {r.start:.2f}-{r.end:.2f}s "
                       f"outside its segment {seg.start:.2f}-{seg.end:.2f}s")
    del words
    return out


def validate_command(cfg: dict) -> None:
    problems = validate_artifact(cfg["path"])
    for p in problems:
        print(p)
    if problems:
        raise TgtError(f"{cfg['path']}: {len(problems)} problem(s)")
    stage = json.loads((Path(cfg["path"]) / "_stage.json").read_text())
    print(f"{cfg['path']}: ok ({stage['stage']} artifact, {len(stage['files'])} files)")
