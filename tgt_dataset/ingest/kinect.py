"""Kinect v2 joint CSV (LabanEditor's input): a pure reader.

A row per frame, no header: `timestamp, 25 x (x, y, z, trackingState)`, usually with a trailing comma.
Timestamps above 1e8 are Kinect ticks of 100 ns, smaller ones milliseconds. Joint order: docs/motion.md.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from tgt_dataset.errors import InputError
from tgt_dataset.input_guard import short, sniff_text

N_JOINTS = 25
N_FIELDS = 1 + 4 * N_JOINTS
TICKS_THRESHOLD = 1e8  # LabanEditor's rule: larger timestamps are 100 ns ticks
TICKS_PER_MS = 10_000.0


@dataclass(frozen=True, eq=False)
class KinectCapture:
    """One Kinect capture: times in ms, positions in metres (Kinect camera space), tracking states."""

    path: str
    timestamps_ms: np.ndarray  # (T,) float64, as recorded (irregular, ~33 ms apart)
    positions: np.ndarray  # (T, 25, 3) float32 (or as asked) metres, camera space (x to the sensor's left, z away)
    states: np.ndarray  # (T, 25) int8: 2 tracked, 1 inferred, 0 not tracked
    in_ticks: bool = True  # the file held Kinect ticks (LabanEditor treats millisecond files differently)

    @property
    def n_frames(self) -> int:
        return int(self.positions.shape[0])


def _fields(line: str) -> list[str]:
    parts = [p.strip() for p in line.split(",")]
    if parts and parts[-1] == "":  # the trailing comma most captures have
        parts.pop()
    return parts


LAYOUT = ("LabanEditor's layout: no header, each row a timestamp and 25 x (x, y, z, state) separated by ','")
_DELIMITERS = {",": "','", ";": "';'", "\t": "tabs"}


def _excerpt(line: str, n: int = 40) -> str:
    """A short, printable quote of a line (tabs shown as \\t)."""
    s = line.strip().replace("\t", "\\t")
    return s[:n] + ("..." if len(s) > n else "")


def _delimiter(line: str) -> str:
    """The separator a line uses most: ',', ';' or a tab."""
    return max(_DELIMITERS, key=lambda d: (line.count(d), d == ","))


def _is_number(field: str) -> bool:
    try:
        float(field)
    except ValueError:
        return False
    return True


def _layout_problem(lines: list[tuple[int, str]]) -> str | None:
    """What is wrong with the layout as a whole (a header line, another delimiter), judged on the first rows;
    None when the first row looks like LabanEditor's."""
    first = lines[0][1]
    found = []
    head = first.strip().split(_delimiter(first))[0].strip()
    if any(c.isalpha() for c in head) and not _is_number(head):  # a name where the timestamp belongs
        d = _delimiter(first)
        kind = "tab-separated" if d == "\t" else f"{_DELIMITERS[d]}-separated"
        found.append(f"a header line ('{_excerpt(first)}', {kind} names)")
        data = lines[1][1] if len(lines) > 1 else ""
    else:
        data = first
    d = _delimiter(data) if data else ","
    if d != "," and data.count(d) >= N_FIELDS - 2:
        found.append(f"{_DELIMITERS[d]} between values")
    if not found:
        return None
    return f"found {' and '.join(found)}; expected {LAYOUT}"


def read_kinect_csv(path, *, drop_truncated_last: bool = True, dtype=np.float32) -> KinectCapture:
    """Read a Kinect v2 CSV. A bad row raises InputError naming the file and the row (1-based line).

    dtype float64 keeps the positions exactly as written (LabanEditor's peak detector works at 1e-6 on the
    normalised energy, where float32 rounding already moves values by ~2e-6).

    A last row cut short (a capture stopped mid-write) is dropped when `drop_truncated_last`, as LabanEditor
    stops reading at the first short row; anywhere else a short row is an error."""
    path = Path(path)
    try:
        sniff_text(path, "kinect_csv", allow_empty=True)  # size cap; binary data refused from the first KB
        text = path.read_text(encoding="utf-8-sig")
    except UnicodeDecodeError as e:
        raise InputError(path, f"not a text CSV ({e.reason})")
    lines = [(i + 1, ln) for i, ln in enumerate(text.splitlines()) if ln.strip()]
    if drop_truncated_last and lines and len(_fields(lines[-1][1])) < N_FIELDS and len(lines) > 1:
        lines.pop()
    if not lines:
        raise InputError(path, "no frames (expected rows of timestamp + 25 x (x, y, z, state))")
    problem = _layout_problem(lines)
    if problem:
        raise InputError(path, problem, record=f"row {lines[0][0]}")
    stamps = np.empty(len(lines), dtype=np.float64)
    values = np.empty((len(lines), 4 * N_JOINTS), dtype=np.float64)
    for r, (lineno, line) in enumerate(lines):
        parts = _fields(line)
        if len(parts) != N_FIELDS:
            raise InputError(path, f"expected {N_FIELDS} fields (timestamp + 25 x (x, y, z, state)), "
                                   f"got {len(parts)}", record=f"row {lineno}")
        try:
            stamps[r] = float(parts[0])  # ticks stay exact: they are far below 2**53
            values[r] = [float(p) for p in parts[1:]]
        except ValueError as e:
            raise InputError(path, f"not a number ({short(e)})", record=f"row {lineno}")
    values = values.reshape(-1, N_JOINTS, 4)
    if not np.isfinite(values).all() or not np.isfinite(stamps).all():
        bad = int(np.flatnonzero(~(np.isfinite(values).all(axis=(1, 2)) & np.isfinite(stamps)))[0])
        raise InputError(path, "non-finite value", record=f"row {lines[bad][0]}")
    back = np.flatnonzero(np.diff(stamps) <= 0)  # one rule for every reader of these files (ingest, laban)
    if back.size:
        k = int(back[0]) + 1
        raise InputError(path, f"timestamps must increase (row {lines[k][0]} is not after row {lines[k - 1][0]})",
                         record=f"row {lines[k][0]}")
    states = values[:, :, 3]
    if not np.isin(states, (0, 1, 2)).all():
        bad = int(np.flatnonzero(~np.isin(states, (0, 1, 2)).all(axis=1))[0])
        raise InputError(path, "tracking state must be 0, 1 or 2", record=f"row {lines[bad][0]}")
    # decided once per file (LabanEditor decides per row; files do not mix the two)
    in_ticks = bool(stamps[0] > TICKS_THRESHOLD)
    return KinectCapture(path=str(path), timestamps_ms=stamps / TICKS_PER_MS if in_ticks else stamps,
                         positions=values[:, :, :3].astype(dtype), states=states.astype(np.int8),
                         in_ticks=in_ticks)
