"""A rerun recording that plays canonical 3D motion with its audio, words and per-frame gesture types."""

from __future__ import annotations

import uuid
from pathlib import Path

import numpy as np

from ..skeletons import CANONICAL_BONES

TYPE_RGB = {"Beat": (255, 170, 60), "Imagistic": (80, 200, 80), "No-Gesture": (160, 160, 160),
            "random": (200, 120, 220), "robot": (90, 160, 255), "": (230, 230, 230)}


def bone_strips(pose: np.ndarray) -> list[np.ndarray]:
    return [np.stack([pose[a], pose[b]]) for a, b in CANONICAL_BONES]


def write_motion_recording(path, positions: np.ndarray, fps: float, *, words=(), spans=(), wav=None,
                           text: str = "", name: str = "tgt", entity: str = "motion") -> Path:
    """positions (T, 13, 3) canonical metres; words: WordTiming-like (text, start, end); spans: dicts with
    type, start, end (seconds). Saves an .rrd file (deterministic recording id from the name)."""
    import rerun as rr

    path = Path(path)
    rec = rr.RecordingStream("tgt", recording_id=uuid.uuid5(uuid.NAMESPACE_URL, f"tgt/{name}"),
                             send_properties=False)
    rec.save(str(path))
    rec.log(entity, rr.ViewCoordinates.RIGHT_HAND_Y_UP, static=True)
    if wav is not None and Path(wav).is_file():
        rec.log("speech/audio", rr.AssetAudio(path=str(wav)), static=True)
    if text:
        rec.log("speech/text", rr.TextDocument(text), static=True)
    frame_rgb = np.tile(np.array(TYPE_RGB[""], np.uint8), (len(positions), 1))
    for s in spans:
        a, b = int(round(s["start"] * fps)), int(round(s["end"] * fps))
        frame_rgb[a:b] = TYPE_RGB.get(s.get("type", ""), TYPE_RGB[""])
    for f, pose in enumerate(np.nan_to_num(positions)):
        rec.set_time("time", duration=f / fps)
        rec.log(f"{entity}/bones", rr.LineStrips3D(bone_strips(pose), colors=[frame_rgb[f]] * len(CANONICAL_BONES),
                                                   radii=0.012))
        rec.log(f"{entity}/joints", rr.Points3D(pose, radii=0.018))
    words = list(words)
    for i, w in enumerate(words):
        rec.set_time("time", duration=float(w.start))
        rec.log("speech/words", rr.StateChange(state=w.text))
        gap_follows = i + 1 == len(words) or words[i + 1].start - w.end > 0.05
        if gap_follows:  # a pause: an empty state until the next word
            rec.set_time("time", duration=float(w.end))
            rec.log("speech/words", rr.StateChange(state="(pause)"))
    for s in spans:
        rec.set_time("time", duration=float(s["start"]))
        rec.log("gesture/type", rr.StateChange(state=str(s.get("type", ""))))
    rec.flush()
    return path
