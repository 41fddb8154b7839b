"""Real reference statistics the synthetic corpus is checked against (algorithms.md §8).

UCI Gesture Phase Segmentation (`realdata/gesture_phase/`): `<rec>_va3.csv` labels every frame D / P / S / H / R
(rest, preparation, stroke, hold, retraction); its rows are the last rows of `<rec>_raw.csv`, whose
`timestamp` column (milliseconds, irregular, 16-30 fps) gives the times. A phase's duration runs from its first
frame's timestamp to the next phase's first frame; pauses in the recording (gaps over `max_gap_s`) count as one
median frame period.
"""

from __future__ import annotations

import csv
from pathlib import Path

import numpy as np

from ..errors import InputError

PHASE_CODES = {"D": "rest", "P": "preparation", "S": "stroke", "H": "hold", "R": "retraction"}


def read_gesture_phase(va3_path) -> tuple[list[str], np.ndarray]:
    """-> (phase per frame, frame times in seconds) for one UCI recording."""
    va3_path = Path(va3_path)
    raw_path = va3_path.with_name(va3_path.name.replace("_va3.csv", "_raw.csv"))
    try:
        with open(va3_path, newline="") as f:
            rows = list(csv.reader(f))
    except FileNotFoundError:
        raise InputError(va3_path, "file is missing") from None
    if not rows or rows[0][-1] != "Phase":
        raise InputError(va3_path, "expected a header ending in 'Phase' (UCI gesture phase *_va3.csv)")
    labels = []
    for i, r in enumerate(rows[1:], start=2):
        code = r[-1].strip() if r else ""
        if code not in PHASE_CODES:
            raise InputError(va3_path, f"unknown phase {code!r}; expected one of {sorted(PHASE_CODES)}", record=i)
        labels.append(PHASE_CODES[code])
    try:
        with open(raw_path, newline="") as f:
            raw = list(csv.DictReader(f))
    except FileNotFoundError:
        raise InputError(raw_path, "the matching *_raw.csv (timestamps) is missing") from None
    if len(raw) < len(labels) or "timestamp" not in (raw[0] if raw else {}):
        raise InputError(raw_path, f"expected a 'timestamp' column and at least {len(labels)} rows")
    try:
        ts = np.array([float(r["timestamp"]) for r in raw[len(raw) - len(labels):]]) / 1000.0
    except ValueError as e:
        raise InputError(raw_path, f"timestamp is not a number ({e})") from None
    return labels, ts


def phase_durations(labels: list[str], times: np.ndarray, max_gap_s: float = 1.0) -> dict[str, list[float]]:
    """Durations (s) of every run of equal labels."""
    dt = np.diff(times)
    period = float(np.median(dt)) if len(dt) else 0.0
    dt = np.where(dt > max_gap_s, period, dt)
    frame_dur = np.append(dt, period)
    out: dict[str, list[float]] = {}
    start = 0
    for i in range(1, len(labels) + 1):
        if i == len(labels) or labels[i] != labels[start]:
            out.setdefault(labels[start], []).append(float(frame_dur[start:i].sum()))
            start = i
    return out


def real_phase_medians(folder) -> dict[str, dict[str, float]]:
    """recording -> phase -> median duration (s), for every *_va3.csv in `folder`."""
    out = {}
    for p in sorted(Path(folder).glob("*_va3.csv")):
        durs = phase_durations(*read_gesture_phase(p))
        out[p.name.replace("_va3.csv", "")] = {k: float(np.median(v)) for k, v in sorted(durs.items())}
    if not out:
        raise InputError(folder, "no *_va3.csv recordings found")
    return out


def real_phase_ranges(folder) -> dict[str, tuple[float, float]]:
    """phase -> (smallest, largest) per-recording median duration."""
    med = real_phase_medians(folder)
    phases = sorted({k for m in med.values() for k in m})
    return {k: (min(m[k] for m in med.values() if k in m), max(m[k] for m in med.values() if k in m)) for k in phases}
