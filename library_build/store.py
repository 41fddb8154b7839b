"""What the three libraries share: the packed motion store, the retrieval record, and a built library's parts
before they are written."""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pandas as pd

from tgt_dataset.artifacts import load_npz, read_table
from tgt_dataset.errors import InputError, TgtError
from tgt_dataset.records import PoseSequence

ENTRY_FILE = "entries.parquet"
MOTION_FILE = "motion.npz"
STATS_FILE = "stats.json"
REJECTS_FILE = "rejects.parquet"


def pack_motions(motions: list[np.ndarray]) -> dict[str, np.ndarray]:
    """Concatenate (T_i, J, 3) motions: {"positions": (sum T_i, J, 3) float32, "offsets": (n + 1,) int64}."""
    lengths = np.array([m.shape[0] for m in motions], dtype=np.int64)
    offsets = np.concatenate([[0], np.cumsum(lengths)]).astype(np.int64)
    if motions:
        positions = np.concatenate([np.asarray(m, dtype=np.float32) for m in motions], axis=0)
    else:
        positions = np.zeros((0, 13, 3), dtype=np.float32)
    return {"positions": positions, "offsets": offsets}


class MotionStore:
    """Read side of pack_motions: entry i's frames are positions[offsets[i]:offsets[i + 1]]."""

    def __init__(self, positions: np.ndarray, offsets: np.ndarray):
        self.positions = positions
        self.offsets = offsets
        if offsets.ndim != 1 or offsets[0] != 0 or offsets[-1] != positions.shape[0] or np.any(np.diff(offsets) < 0):
            raise TgtError(f"motion offsets do not match the {positions.shape[0]} stored frames")

    def __len__(self) -> int:
        return int(self.offsets.shape[0] - 1)

    def __getitem__(self, i: int) -> np.ndarray:
        return self.positions[self.offsets[i]:self.offsets[i + 1]]

    @property
    def lengths(self) -> np.ndarray:
        return np.diff(self.offsets)


@dataclass(frozen=True, eq=False)
class Retrieval:
    """A gesture taken from a library, ready for the generator.

    motion: (T, 13, 3) float32 canonical joints (tgt_dataset.skeletons.CANONICAL order), root_rel_m, at `fps`;
    already warped / stretched when the query asked for a length. keyframes: frames of `motion` that carry the
    entry's keyframes (for a beat: the audio keyframes its motion keyframes were put on)."""

    library: str  # "imagistic" | "beat" | "no_gesture"
    entry_id: str  # the gesture id in the source corpus
    entry: int  # row in the library's entries table
    motion: np.ndarray
    fps: float
    keyframes: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=np.int64))
    source_frames: int = 0  # the entry's own length before warping
    detail: dict = field(default_factory=dict)  # library-specific: cluster, word, similarity, cost, ...

    @property
    def n_frames(self) -> int:
        return int(self.motion.shape[0])

    def pose(self, start: float = 0.0) -> PoseSequence:
        return PoseSequence(positions=self.motion.astype(np.float32), fps=self.fps, skeleton="canonical",
                            space="root_rel_m", start=start)


@dataclass
class BuiltLibrary:
    """A library in memory, as a build function returns it and the stage writes it."""

    name: str
    entries: pd.DataFrame
    arrays: dict[str, np.ndarray]  # written to motion.npz (positions, offsets and per-library arrays)
    stats: dict
    rejects: pd.DataFrame
    tables: dict[str, pd.DataFrame] = field(default_factory=dict)  # extra tables: name -> frame
    npz: dict[str, dict[str, np.ndarray]] = field(default_factory=dict)  # extra npz files: name -> arrays

    def write(self, writer, subdir: str) -> None:
        """Into an open tgt_dataset.artifacts.ArtifactWriter, under `subdir/`."""
        writer.write_table(f"{subdir}/{Path(ENTRY_FILE).stem}", self.entries)
        writer.write_table(f"{subdir}/{Path(REJECTS_FILE).stem}", self.rejects)
        writer.write_npz(f"{subdir}/{MOTION_FILE}", self.arrays)
        for name, df in self.tables.items():
            writer.write_table(f"{subdir}/{name}", df)
        for name, arrays in self.npz.items():
            writer.write_npz(f"{subdir}/{name}.npz", arrays)
        writer.write_json(f"{subdir}/{STATS_FILE}", self.stats)


def read_library_files(path: Path, required: dict[str, str]) -> tuple[pd.DataFrame, dict[str, np.ndarray]]:
    """entries.parquet (checked for the required columns) and motion.npz of one library folder."""
    path = Path(path)
    if not path.is_dir():
        raise InputError(path, "library folder is missing")
    entries = read_table(path / ENTRY_FILE, required)
    arrays = load_npz(path / MOTION_FILE)
    for key in ("positions", "offsets"):
        if key not in arrays:
            raise InputError(path / MOTION_FILE, f"missing array {key!r}; arrays: {sorted(arrays)}")
    if arrays["offsets"].shape[0] != len(entries) + 1:
        raise InputError(path / MOTION_FILE, f"{arrays['offsets'].shape[0] - 1} motions for {len(entries)} entries")
    return entries, arrays


def as_rng(rng) -> np.random.Generator:
    """A Generator from a Generator, an int seed, or None (seed 0: retrieval is reproducible by default)."""
    if isinstance(rng, np.random.Generator):
        return rng
    return np.random.default_rng(0 if rng is None else int(rng))


def frame_summary(lengths) -> dict:
    a = np.asarray(lengths, dtype=np.float64)
    if a.size == 0:
        return {"count": 0}
    return {"count": int(a.size), "min": int(a.min()), "median": float(np.median(a)), "max": int(a.max()),
            "total": int(a.sum())}


def reject_summary(rejects: pd.DataFrame) -> dict:
    if rejects.empty:
        return {}
    return {f"{k}:{r}": int(n) for (k, r), n in rejects.groupby(["kind", "reason"]).size().items()}
