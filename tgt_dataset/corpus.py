"""The corpus artifact: segments, words and gestures as parquet tables, poses as one npz per segment.

Layout (docs/artifacts.md):
  segments.parquet  id, video, speaker, start, end, split, text, fps, pose_file
  words.parquet     segment, index, text, start, end            (video seconds)
  gestures.parquet  id, segment, start, end, type, words, agreement, workers, concept, source
  poses/<id>.npz    per stream s ("2d", "3d", ...): s__positions, s__confidence, s__filled, s__meta (JSON)
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pandas as pd

from .artifacts import ArtifactWriter, load_npz, read_stage, read_table
from .errors import InputError, TgtError
from .records import GESTURE_TYPES, GestureAnnotation, PoseSequence, Segment, WordTiming

SEGMENT_COLUMNS = {"id": "str", "video": "str", "speaker": "str", "start": "float", "end": "float",
                   "split": "str", "fps": "float", "pose_file": "str"}
WORD_COLUMNS = {"segment": "str", "index": "int", "text": "str", "start": "float", "end": "float"}
GESTURE_COLUMNS = {"id": "str", "segment": "str", "start": "float", "end": "float", "type": "str",
                   "words": "list", "source": "str"}


def pose_arrays(stream: str, seq: PoseSequence) -> dict[str, np.ndarray]:
    meta = {"fps": float(seq.fps), "skeleton": seq.skeleton, "space": seq.space, "start": float(seq.start)}
    out = {f"{stream}__positions": seq.positions.astype(np.float32),
           f"{stream}__meta": np.array(json.dumps(meta, sort_keys=True))}
    if seq.confidence is not None:
        out[f"{stream}__confidence"] = seq.confidence.astype(np.float32)
    if seq.filled is not None:
        out[f"{stream}__filled"] = seq.filled.astype(bool)
    return out


def pose_from_arrays(arrays: dict[str, np.ndarray], stream: str, path) -> PoseSequence:
    key = f"{stream}__positions"
    if key not in arrays:
        streams = sorted({k.split("__")[0] for k in arrays})
        raise InputError(path, f"no pose stream {stream!r}; streams: {streams}")
    try:
        meta = json.loads(str(arrays[f"{stream}__meta"]))
        return PoseSequence(positions=arrays[key], fps=meta["fps"], skeleton=meta["skeleton"],
                            space=meta["space"], start=meta.get("start", 0.0),
                            confidence=arrays.get(f"{stream}__confidence"),
                            filled=arrays.get(f"{stream}__filled"))
    except (KeyError, ValueError, TgtError) as e:
        raise InputError(path, f"pose stream {stream!r} is malformed ({e})")


@dataclass
class CorpusData:
    """Everything a corpus writer needs, in memory."""

    segments: list[Segment] = field(default_factory=list)
    poses: dict[str, dict[str, PoseSequence]] = field(default_factory=dict)  # segment id -> stream -> seq
    gestures: list[GestureAnnotation] = field(default_factory=list)
    fps: dict[str, float] = field(default_factory=dict)  # segment id -> pose fps (when it has poses)


def segments_frame(segments: list[Segment], poses: dict, fps: dict) -> pd.DataFrame:
    return pd.DataFrame({
        "id": [s.id for s in segments], "video": [s.video for s in segments],
        "speaker": [s.speaker for s in segments],
        "start": [float(s.start) for s in segments], "end": [float(s.end) for s in segments],
        "split": [s.split for s in segments], "text": [s.text for s in segments],
        "fps": [float(fps.get(s.id, 0.0)) for s in segments],
        "pose_file": [f"poses/{s.id}.npz" if s.id in poses else "" for s in segments],
    }, columns=list(SEGMENT_COLUMNS) + ["text"])


def words_frame(segments: list[Segment]) -> pd.DataFrame:
    rows = [(s.id, i, w.text, float(w.start), float(w.end)) for s in segments for i, w in enumerate(s.words)]
    return pd.DataFrame(rows, columns=list(WORD_COLUMNS)).astype({"index": "int64"})


def gestures_frame(gestures: list[GestureAnnotation]) -> pd.DataFrame:
    return pd.DataFrame({
        "id": [g.id for g in gestures], "segment": [g.segment for g in gestures],
        "start": [float(g.start) for g in gestures], "end": [float(g.end) for g in gestures],
        "type": [g.type for g in gestures], "words": [list(g.words) for g in gestures],
        "agreement": [float(g.agreement) for g in gestures], "workers": [list(g.workers) for g in gestures],
        "concept": [g.concept for g in gestures], "source": [g.source for g in gestures],
    }, columns=["id", "segment", "start", "end", "type", "words", "agreement", "workers", "concept", "source"])


def write_corpus(writer: ArtifactWriter, data: CorpusData) -> None:
    """Write a corpus into an open artifact writer (see artifacts.artifact_writer)."""
    ids = [s.id for s in data.segments]
    if len(set(ids)) != len(ids):
        dup = next(i for i in ids if ids.count(i) > 1)
        raise TgtError(f"duplicate segment id {dup!r}")
    for sid, streams in sorted(data.poses.items()):
        arrays = {}
        for stream, seq in streams.items():
            arrays.update(pose_arrays(stream, seq))
        writer.write_npz(f"poses/{sid}.npz", arrays)
    fps = dict(data.fps)
    for sid, streams in data.poses.items():
        fps.setdefault(sid, next(iter(streams.values())).fps)
    writer.write_table("segments", segments_frame(data.segments, data.poses, fps))
    writer.write_table("words", words_frame(data.segments))
    writer.write_table("gestures", gestures_frame(data.gestures))
    writer.counts.update(segments=len(data.segments), words=sum(len(s.words) for s in data.segments),
                         gestures=len(data.gestures),
                         frames=int(sum(next(iter(v.values())).n_frames for v in data.poses.values())))


class Corpus:
    """Read access to a corpus artifact, validated on open; poses load lazily per segment."""

    def __init__(self, path):
        self.path = Path(path)
        self.stage = read_stage(self.path)
        from .skeleton_store import register_corpus_skeletons

        register_corpus_skeletons(self.path)  # BVH rigs and other skeletons defined at ingest
        self.segments_df = read_table(self.path / "segments.parquet", SEGMENT_COLUMNS)
        self.words_df = read_table(self.path / "words.parquet", WORD_COLUMNS)
        self.gestures_df = read_table(self.path / "gestures.parquet", GESTURE_COLUMNS)
        self._check()
        self._index = {sid: i for i, sid in enumerate(self.segments_df["id"])}
        self._words = {sid: g for sid, g in self.words_df.groupby("segment", sort=False)}

    def _check(self) -> None:
        seg = self.segments_df
        p = self.path / "segments.parquet"
        dup = seg["id"].duplicated()
        if dup.any():
            i = int(np.flatnonzero(dup)[0])
            raise InputError(p, f"duplicate segment id {seg['id'].iloc[i]!r}", record=i)
        bad = np.flatnonzero(~(seg["end"] >= seg["start"]))
        if len(bad):
            raise InputError(p, f"segment {seg['id'].iloc[bad[0]]!r} ends before it starts", record=int(bad[0]))
        known = set(seg["id"])
        for name, df in (("words", self.words_df), ("gestures", self.gestures_df)):
            orphan = np.flatnonzero(~df["segment"].isin(known).to_numpy())
            if len(orphan):
                raise InputError(self.path / f"{name}.parquet",
                                 f"segment {df['segment'].iloc[orphan[0]]!r} is not in segments.parquet",
                                 record=int(orphan[0]))
        w = self.words_df
        bad = np.flatnonzero(~(w["end"] >= w["start"]).to_numpy())
        if len(bad):
            raise InputError(self.path / "words.parquet", "word ends before it starts", record=int(bad[0]))
        g = self.gestures_df
        bad = np.flatnonzero(~g["type"].isin(GESTURE_TYPES).to_numpy())
        if len(bad):
            raise InputError(self.path / "gestures.parquet",
                             f"unknown type {g['type'].iloc[bad[0]]!r}; expected {GESTURE_TYPES}", record=int(bad[0]))
        for i, f in enumerate(seg["pose_file"]):
            if f and not (self.path / f).is_file():
                raise InputError(p, f"pose file {f} is missing", record=i)

    # -- records -------------------------------------------------------------------------------------------
    @property
    def segment_ids(self) -> list[str]:
        return list(self.segments_df["id"])

    def __len__(self) -> int:
        return len(self.segments_df)

    def segment(self, sid: str) -> Segment:
        if sid not in self._index:
            raise TgtError(f"{self.path}: no segment {sid!r} (it has {len(self)} segments, e.g. "
                           f"{', '.join(self.segment_ids[:3])})")
        r = self.segments_df.iloc[self._index[sid]]
        w = self._words.get(sid)
        words = () if w is None else tuple(
            WordTiming(t, float(a), float(b)) for t, a, b in
            w.sort_values("index")[["text", "start", "end"]].itertuples(index=False))
        return Segment(id=sid, video=r["video"], speaker=r["speaker"], start=float(r["start"]),
                       end=float(r["end"]), words=words, split=r["split"])

    def segments(self) -> list[Segment]:
        return [self.segment(s) for s in self.segment_ids]

    def gestures(self, segment: str | None = None) -> list[GestureAnnotation]:
        g = self.gestures_df if segment is None else self.gestures_df[self.gestures_df["segment"] == segment]
        return [GestureAnnotation(segment=r.segment, start=float(r.start), end=float(r.end), type=r.type,
                                  words=tuple(r.words), agreement=float(r.agreement) if "agreement" in g else np.nan,
                                  workers=tuple(r.workers) if "workers" in g else (), id=r.id,
                                  concept=getattr(r, "concept", "") or "", source=r.source)
                for r in g.itertuples(index=False)]

    def has_poses(self, sid: str) -> bool:
        return bool(self.segments_df["pose_file"].iloc[self._index[sid]])

    def streams(self, sid: str) -> list[str]:
        if not self.has_poses(sid):
            return []
        arrays = load_npz(self.path / self.segments_df["pose_file"].iloc[self._index[sid]])
        return sorted({k.split("__")[0] for k in arrays})

    def pose(self, sid: str, stream: str = "3d") -> PoseSequence:
        self.segment(sid)
        f = self.segments_df["pose_file"].iloc[self._index[sid]]
        if not f:
            raise TgtError(f"{self.path}: segment {sid!r} has no poses")
        path = self.path / f
        return pose_from_arrays(load_npz(path), stream, path)

    def poses(self, sid: str) -> dict[str, PoseSequence]:
        f = self.segments_df["pose_file"].iloc[self._index[sid]]
        if not f:
            return {}
        path = self.path / f
        arrays = load_npz(path)
        return {s: pose_from_arrays(arrays, s, path) for s in sorted({k.split("__")[0] for k in arrays})}

    def load(self) -> CorpusData:
        """The whole corpus in memory (for stages that rewrite it)."""
        segs = self.segments()
        poses = {s.id: self.poses(s.id) for s in segs if self.has_poses(s.id)}
        fps = dict(zip(self.segments_df["id"], self.segments_df["fps"]))
        return CorpusData(segments=segs, poses=poses, gestures=self.gestures(), fps=fps)


def read_corpus(path) -> Corpus:
    p = Path(path)
    if p.is_dir() and not (p / "segments.parquet").exists() and (p / "corpus" / "_stage.json").exists():
        p = p / "corpus"  # a synth output folder holds its corpus artifact in corpus/
    return Corpus(p)
