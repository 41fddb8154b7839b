"""The beat library: every beat gesture with its motion-energy keyframes, indexed by keyframe count.

Keyframes are the interior peaks of the "total" motion energy of both wrists (tgt_dataset.motion.keyframes:
high where the hands stop or turn), the paper's "local maxima of the motion energy distribution of both hands".
The first and last frames are not beat keyframes: audio keyframes are interior maxima of the intensity too.

Query (algorithms.md §6): the audio's keyframe frames and length -> a gesture with the same keyframe count
(the nearest count when none has it) and the closest length, warped piecewise-linearly
(tgt_dataset.motion.warp.warp_to_keyframes) so each motion keyframe lands exactly on its audio keyframe.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd

from tgt_dataset.errors import TgtError
from tgt_dataset.motion.keyframes import motion_energy, peak_indices
from tgt_dataset.motion.warp import warp_to_keyframes
from tgt_dataset.timeseries import resample_length

from .clips import WRIST_L, WRIST_R, GestureClip, reject_row, rejects_frame
from .store import BuiltLibrary, MotionStore, Retrieval, frame_summary, pack_motions, read_library_files, \
    reject_summary

ENTRY_COLUMNS = {"id": "str", "segment": "str", "n_frames": "int", "n_keyframes": "int", "keyframes": "list"}


@dataclass(frozen=True)
class BeatParams:
    min_keyframes: int = 1
    max_keyframes: int = 16
    window: int = 31  # energy smoothing (LabanEditor's)
    sigma: float = 5.0
    edge_guard: int = 3  # no keyframe this close to an end of a clip without context


def beat_keyframes(motion: np.ndarray, fps: float, window: int = 31, sigma: float = 5.0,
                   before: np.ndarray | None = None, after: np.ndarray | None = None,
                   edge_guard: int = 3) -> np.ndarray:
    """Frames of `motion` where the motion energy of both wrists peaks (int64, increasing).

    before/after: the motion around the gesture, so the smoothing near the clip's ends sees real motion. The
    energy is still unreliable within a few frames of an end without context (the replicated edge looks like
    a stop), and a keyframe on the clip's first or last frame cannot be warped onto speech: peaks closer than
    `edge_guard` frames to an end without context, and peaks on the end frames themselves, are left out."""
    n = motion.shape[0]
    if n < 3:
        return np.zeros(0, dtype=np.int64)
    nb = 0 if before is None else before.shape[0]
    na = 0 if after is None else after.shape[0]
    parts = [p for p in (before, motion, after) if p is not None and p.shape[0]]
    full = np.concatenate(parts, axis=0) if len(parts) > 1 else motion
    times_ms = np.arange(full.shape[0], dtype=np.float64) * (1000.0 / fps)
    peaks = peak_indices(motion_energy(full[:, WRIST_L], full[:, WRIST_R], times_ms, window, sigma)) - nb
    lo = 1 if nb else max(1, edge_guard)
    hi = n - 2 if na else min(n - 2, n - 1 - edge_guard)
    return peaks[(peaks >= lo) & (peaks <= hi)].astype(np.int64)


def build_beat_library(clips: list[GestureClip], params: BeatParams = BeatParams(),
                       rejects: list[dict] | None = None) -> BuiltLibrary:
    """Keyframes for every (screened) clip; clips with a keyframe count outside the range are rejected.
    Entries are sorted by (keyframe count, length, id): the table itself is the index."""
    rejects = list(rejects or [])
    kept, keys = [], []
    for c in clips:
        kf = beat_keyframes(c.motion, c.fps, params.window, params.sigma, c.before, c.after, params.edge_guard)
        if not params.min_keyframes <= kf.size <= params.max_keyframes:
            rejects.append(reject_row(c, "keyframes_out_of_range", f"{kf.size} keyframes, accepted "
                                      f"{params.min_keyframes}-{params.max_keyframes}"))
            continue
        kept.append(c)
        keys.append(kf)
    order = sorted(range(len(kept)), key=lambda i: (keys[i].size, kept[i].n_frames, kept[i].id))
    kept = [kept[i] for i in order]
    keys = [keys[i] for i in order]
    entries = pd.DataFrame({
        "id": [c.id for c in kept], "segment": [c.segment for c in kept],
        "start": [c.start for c in kept], "end": [c.end for c in kept],
        "n_frames": np.array([c.n_frames for c in kept], dtype=np.int64),
        "n_keyframes": np.array([k.size for k in keys], dtype=np.int64),
        "keyframes": [k.tolist() for k in keys], "concept": [c.concept for c in kept],
    })
    arrays = pack_motions([c.motion for c in kept])
    counts = entries["n_keyframes"].value_counts().sort_index()
    rej = rejects_frame(rejects)
    stats = {"library": "beat", "entries": len(kept), "frames": frame_summary(entries["n_frames"]),
             "keyframe_counts": {str(k): int(v) for k, v in counts.items()},
             "params": vars(params), "rejects": reject_summary(rej)}
    return BuiltLibrary("beat", entries, arrays, stats, rej)


def match_keyframes(src: np.ndarray, n_src: int, dst: np.ndarray, n_dst: int) -> tuple[np.ndarray, np.ndarray]:
    """Pair keyframes of two lists of different sizes: keep min(len) of each, order preserved, minimising the
    summed difference of their relative times (frame / length). Equal sizes pair one to one."""
    src, dst = np.asarray(src, dtype=np.int64), np.asarray(dst, dtype=np.int64)
    if src.size == dst.size:
        return src, dst
    flip = src.size < dst.size
    long, short = (dst, src) if flip else (src, dst)
    n_long, n_short = (n_dst, n_src) if flip else (n_src, n_dst)
    rl = long / max(n_long - 1, 1)
    rs = short / max(n_short - 1, 1)
    n, m = long.size, short.size
    if m == 0:
        return np.zeros(0, np.int64), np.zeros(0, np.int64)
    cost = np.abs(rl[:, None] - rs[None, :])  # (n, m)
    best = np.full((n + 1, m + 1), np.inf)
    best[:, 0] = 0.0
    take = np.zeros((n + 1, m + 1), dtype=bool)
    for i in range(1, n + 1):
        for j in range(1, min(i, m) + 1):
            use = best[i - 1, j - 1] + cost[i - 1, j - 1]
            if use <= best[i - 1, j]:
                best[i, j], take[i, j] = use, True
            else:
                best[i, j] = best[i - 1, j]
    chosen, i, j = [], n, m
    while j > 0:
        if take[i, j]:
            chosen.append(i - 1)
            j -= 1
        i -= 1
    sel = long[np.array(chosen[::-1], dtype=np.int64)]
    return (short, sel) if flip else (sel, short)


def limit_speedup(src: np.ndarray, n_src: int, dst: np.ndarray, n_dst: int, max_speedup: float
                  ) -> tuple[np.ndarray, np.ndarray]:
    """Drop keyframe pairs (left to right) whose piece of motion would play more than `max_speedup` times
    faster than it was recorded: a beat that cannot follow audio keyframes that close hits fewer of them. The
    last piece (to the end of both) is checked too, dropping pairs from the right."""
    src, dst = np.asarray(src, dtype=np.int64), np.asarray(dst, dtype=np.int64)
    if max_speedup <= 0 or src.size == 0:
        return src, dst
    keep, s0, d0 = [], 0, 0
    for s, d in zip(src, dst):
        if d > d0 and (s - s0) <= max_speedup * (d - d0):
            keep.append((s, d))
            s0, d0 = s, d
    while keep and (n_src - 1 - keep[-1][0]) > max_speedup * max(n_dst - 1 - keep[-1][1], 1):
        keep.pop()
    if not keep:
        return np.zeros(0, np.int64), np.zeros(0, np.int64)
    a = np.array(keep, dtype=np.int64)
    return a[:, 0], a[:, 1]


class BeatLibrary:
    """Beat gestures indexed by keyframe count. Load with BeatLibrary.load(dir) or library.load_libraries."""

    name = "beat"

    def __init__(self, entries: pd.DataFrame, store: MotionStore, fps: float):
        self.entries = entries.reset_index(drop=True)
        self.store = store
        self.fps = float(fps)
        self.counts = self.entries["n_keyframes"].to_numpy(dtype=np.int64)
        self.lengths = self.entries["n_frames"].to_numpy(dtype=np.int64)
        self.keyframes = [np.asarray(k, dtype=np.int64) for k in self.entries["keyframes"]]
        order = np.lexsort((self.lengths, self.counts))
        if not np.array_equal(order, np.arange(len(order))):  # a table not written by build: index it here
            self.entries = self.entries.iloc[order].reset_index(drop=True)
            self.counts, self.lengths = self.counts[order], self.lengths[order]
            self.keyframes = [self.keyframes[i] for i in order]
            self._order = order
        else:
            self._order = None
        self._entry_ids = self.entries["id"].astype(str).tolist()
        self.available = np.unique(self.counts)

    @classmethod
    def load(cls, path, fps: float = 25.0) -> "BeatLibrary":
        entries, arrays = read_library_files(Path(path), ENTRY_COLUMNS)
        return cls(entries, MotionStore(arrays["positions"], arrays["offsets"]), fps)

    def __len__(self) -> int:
        return len(self.entries)

    def motion(self, i: int) -> np.ndarray:
        return self.store[int(self._order[i]) if self._order is not None else i]

    def select(self, n_keyframes: int, n_frames: int) -> int:
        """Row of the entry with the same keyframe count (else the nearest count, ties to more keyframes) and
        the closest length (ties to the shorter)."""
        if len(self) == 0:
            raise TgtError("the beat library is empty")
        gap = np.abs(self.available - int(n_keyframes))
        count = int(self.available[np.flatnonzero(gap == gap.min())[-1]])
        lo, hi = np.searchsorted(self.counts, count, "left"), np.searchsorted(self.counts, count, "right")
        j = lo + int(np.searchsorted(self.lengths[lo:hi], int(n_frames)))
        cands = [c for c in (j - 1, j) if lo <= c < hi]
        return min(cands, key=lambda c: (abs(int(self.lengths[c]) - int(n_frames)), c))

    def query(self, audio_keyframes, n_frames: int, shorten: str = "drop", max_speedup: float = 0.0) -> Retrieval:
        """audio_keyframes: increasing frame indices (at the library fps) in [0, n_frames) -> the warped gesture,
        n_frames long, whose motion keyframes sit on the audio keyframes. shorten: how a piece that gets shorter
        is played (drop: evenly spaced original frames, the authors'; interpolate: resampled). max_speedup > 0:
        keyframe pairs that would play a piece faster than that are not used (limit_speedup; 0: the authors')."""
        akf = np.asarray(audio_keyframes, dtype=np.int64).reshape(-1)
        n_frames = int(n_frames)
        if n_frames < 1:
            raise TgtError(f"beat query: n_frames must be positive, got {n_frames}")
        if akf.size and (np.any(np.diff(akf) <= 0) or akf[0] < 0 or akf[-1] >= n_frames):
            raise TgtError(f"beat query: audio keyframes must increase within [0, {n_frames}), got {akf.tolist()}")
        i = self.select(akf.size, n_frames)
        motion = self.motion(i)
        src, dst = match_keyframes(self.keyframes[i], motion.shape[0], akf, n_frames)
        src, dst = limit_speedup(src, motion.shape[0], dst, n_frames, max_speedup)
        if src.size:
            out = warp_to_keyframes(motion, src, dst, n_out=n_frames, shorten=shorten)
        else:
            out = resample_length(motion, n_frames)
        return Retrieval(library="beat", entry_id=self._entry_ids[int(i)], entry=int(i), motion=out,
                         fps=self.fps, keyframes=dst, source_frames=int(motion.shape[0]),
                         detail={"source_keyframes": src, "n_keyframes": int(self.counts[i]),
                                 "audio_keyframes": akf, "exact_count": bool(self.counts[i] == akf.size)})
