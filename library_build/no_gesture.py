"""The no-gesture library: every no-gesture motion with its frame count and the Labanotation of its first and
last keyframes, for Labanotation-distance queries.

Keyframes are LabanEditor's "total" ones with the first frame kept (tgt_dataset.motion.keyframes), so the
first and last keyframes are the motion's first and last frames; each gets its four limb states
(tgt_dataset.motion.laban). A query gives the previous gesture's last keyframe and the next gesture's first
one; the cost is the Labanotation distance (tgt_dataset.motion.distance, both wrists) from the previous state
to an entry's first keyframe plus from its last keyframe to the next state. Among the cheapest, the entry whose
length needs the least stretching wins; it is stretched to the asked length (timeseries.resample_length).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd

from tgt_dataset.errors import TgtError
from tgt_dataset.motion.distance import ScoreBank
from tgt_dataset.motion.keyframes import total_keyframes
from tgt_dataset.motion.laban import LIMBS, STATES, labanotation_from_positions
from tgt_dataset.timeseries import resample_length

from .clips import WRIST_L, WRIST_R, GestureClip, rejects_frame
from .store import BuiltLibrary, MotionStore, Retrieval, frame_summary, pack_motions, read_library_files, \
    reject_summary

ENTRY_COLUMNS = {"id": "str", "segment": "str", "n_frames": "int", "laban_first": "list", "laban_last": "list"}
TIE = 1e-9


@dataclass(frozen=True)
class NoGestureParams:
    window: int = 31
    sigma: float = 5.0


def laban_keyframes(motion: np.ndarray, fps: float, window: int = 31, sigma: float = 5.0
                    ) -> tuple[np.ndarray, np.ndarray]:
    """(keyframe frames (K,) with the first and last frame, their limb states (K, 4) int8 in laban.LIMBS order)."""
    n = motion.shape[0]
    times_ms = np.arange(n, dtype=np.float64) * (1000.0 / fps)
    kf = total_keyframes(motion[:, WRIST_L], motion[:, WRIST_R], times_ms, window, sigma, include_first=True)
    codes = labanotation_from_positions(motion[kf], "canonical")
    return kf.astype(np.int64), codes


def end_labans(motion: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Limb states (4,) of a motion's first and last frames: what a neighbouring gesture offers a no-gesture
    query (the first and last "total" keyframes are always the first and last frames)."""
    codes = labanotation_from_positions(np.asarray(motion)[[0, -1]], "canonical")
    return codes[0], codes[1]


def build_no_gesture_library(clips: list[GestureClip], params: NoGestureParams = NoGestureParams(),
                             rejects: list[dict] | None = None) -> BuiltLibrary:
    kf_list, codes_list = [], []
    for c in clips:
        kf, codes = laban_keyframes(c.motion, c.fps, params.window, params.sigma)
        kf_list.append(kf)
        codes_list.append(codes)
    entries = pd.DataFrame({
        "id": [c.id for c in clips], "segment": [c.segment for c in clips],
        "start": [c.start for c in clips], "end": [c.end for c in clips],
        "n_frames": np.array([c.n_frames for c in clips], dtype=np.int64),
        "keyframes": [k.tolist() for k in kf_list],
        "laban": [c.astype(int).tolist() for c in codes_list],  # (K, 4) per entry
        "laban_first": [c[0].astype(int).tolist() for c in codes_list],
        "laban_last": [c[-1].astype(int).tolist() for c in codes_list],
        "concept": [c.concept for c in clips],
    })
    arrays = pack_motions([c.motion for c in clips])
    arrays["laban_first"] = np.array([c[0] for c in codes_list], dtype=np.int8).reshape(-1, len(LIMBS))
    arrays["laban_last"] = np.array([c[-1] for c in codes_list], dtype=np.int8).reshape(-1, len(LIMBS))
    rej = rejects_frame(list(rejects or []))
    stats = {"library": "no_gesture", "entries": len(clips), "frames": frame_summary(entries["n_frames"]),
             "end_states": _state_histogram(arrays["laban_first"], arrays["laban_last"]),
             "params": vars(params), "rejects": reject_summary(rej)}
    return BuiltLibrary("no_gesture", entries, arrays, stats, rej)


def _state_histogram(first: np.ndarray, last: np.ndarray) -> dict:
    """Most common first/last states per wrist, as 'Direction Level': count (for stats.json)."""
    out = {}
    for limb in ("right wrist", "left wrist"):
        j = LIMBS.index(limb)
        codes, counts = np.unique(np.concatenate([first[:, j], last[:, j]]), return_counts=True)
        top = np.argsort(-counts)[:5]
        out[limb] = {(" ".join(STATES[int(codes[t])]) if codes[t] >= 0 else "unknown"): int(counts[t]) for t in top}
    return out


def _as_state(value, what: str) -> np.ndarray | None:
    if value is None:
        return None
    v = np.asarray(getattr(value, "limbs", value), dtype=np.int64)
    if v.ndim == 2:  # a score or (K, 4) codes: the neighbour side decides which keyframe counts
        v = v[-1] if what == "prev" else v[0]
    if v.shape != (len(LIMBS),):
        raise TgtError(f"no-gesture query: {what} must be 4 limb states ({', '.join(LIMBS)}), got shape {v.shape}")
    return v


class NoGestureLibrary:
    """No-gesture motions with their end Labanotation. Load with NoGestureLibrary.load(dir)."""

    name = "no_gesture"

    def __init__(self, entries: pd.DataFrame, store: MotionStore, laban_first: np.ndarray,
                 laban_last: np.ndarray, fps: float):
        self.entries = entries.reset_index(drop=True)
        self.store = store
        self.fps = float(fps)
        self.laban_first = np.asarray(laban_first, dtype=np.int64)
        self.laban_last = np.asarray(laban_last, dtype=np.int64)
        self.lengths = self.entries["n_frames"].to_numpy(dtype=np.int64)
        self._entry_ids = self.entries["id"].astype(str).tolist()
        self._first = ScoreBank(list(self.laban_first[:, None, :]))  # one-keyframe scores, for distances
        self._last = ScoreBank(list(self.laban_last[:, None, :]))

    @classmethod
    def load(cls, path, fps: float = 25.0) -> "NoGestureLibrary":
        entries, arrays = read_library_files(Path(path), ENTRY_COLUMNS)
        return cls(entries, MotionStore(arrays["positions"], arrays["offsets"]), arrays["laban_first"],
                   arrays["laban_last"], fps)

    def __len__(self) -> int:
        return len(self.entries)

    def costs(self, prev_laban=None, next_laban=None) -> np.ndarray:
        """(n,) distance of each entry: previous state -> its first keyframe plus its last keyframe -> next."""
        prev, nxt = _as_state(prev_laban, "prev"), _as_state(next_laban, "next")
        cost = np.zeros(len(self))
        if prev is not None:
            cost += self._first.distances(prev[None])
        if nxt is not None:
            cost += self._last.distances(nxt[None])
        return cost

    def select(self, prev_laban=None, next_laban=None, n_frames: int | None = None) -> tuple[int, float]:
        if len(self) == 0:
            raise TgtError("the no-gesture library is empty")
        cost = self.costs(prev_laban, next_laban)
        cands = np.flatnonzero(cost <= cost.min() + TIE)
        if n_frames is not None and cands.size > 1:
            stretch = np.abs(np.log(self.lengths[cands] / max(int(n_frames), 1)))
            cands = cands[np.flatnonzero(stretch <= stretch.min() + TIE)]
        i = int(cands[0])
        return i, float(cost[i])

    def query(self, prev_laban=None, next_laban=None, n_frames: int | None = None) -> Retrieval:
        """prev_laban: the previous gesture's last keyframe (4 limb states, or a score/(K, 4) codes: its last
        row); next_laban: the next gesture's first keyframe (its first row); either may be None at the start or
        end of speech. n_frames: the span's length (None: the entry's own). -> the stretched motion."""
        i, cost = self.select(prev_laban, next_laban, n_frames)
        motion = self.store[i]
        n_out = motion.shape[0] if n_frames is None else int(n_frames)
        if n_out < 1:
            raise TgtError(f"no-gesture query: n_frames must be positive, got {n_out}")
        out = resample_length(motion, n_out) if n_out != motion.shape[0] else motion.copy()
        return Retrieval(library="no_gesture", entry_id=self._entry_ids[i], entry=i, motion=out,
                         fps=self.fps, keyframes=np.array(sorted({0, n_out - 1}), dtype=np.int64),
                         source_frames=int(motion.shape[0]),
                         detail={"cost": cost, "laban_first": self.laban_first[i].copy(),
                                 "laban_last": self.laban_last[i].copy()})
