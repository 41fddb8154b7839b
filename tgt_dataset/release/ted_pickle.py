"""The TED Gesture-Type pickle format (algorithms.md §1.1): a dict of 9 parallel lists.

Skeletons are Kinect v2 25-joint 3D (metres, Kinect camera axes) at 25 fps; frame numbers are frames of the
video at 25 fps; `remark` holds the representative words (Imagistic only)."""

from __future__ import annotations

import pickle

import numpy as np

from ..corpus import Corpus
from ..skeletons import canonical_to_kinect

KEYS = ("vid_id", "gesture_id", "gesture_type", "start_frame_no", "end_frame_no", "text", "remark",
        "word_timestamp", "skeletons")
FPS = 25.0


def gesture_slice(pose, seg_start: float, start: float, end: float) -> np.ndarray:
    """Frames of `pose` (which starts at the segment start) covering [start, end) in video seconds."""
    a = int(round((start - seg_start) * pose.fps))
    b = int(round((end - seg_start) * pose.fps))
    a = min(max(a, 0), pose.n_frames)
    return pose.positions[a:max(b, a + 1)]


def to_ted_gesture_type(corpus: Corpus, stream: str = "3d") -> dict[str, list]:
    out = {k: [] for k in KEYS}
    counters: dict[str, int] = {}
    for g in sorted(corpus.gestures(), key=lambda g: (g.segment, g.start)):
        seg = corpus.segment(g.segment)
        idx = counters.get(seg.id, 0)
        counters[seg.id] = idx + 1
        skel = np.zeros((0, 25, 3), np.float32)
        if corpus.has_poses(seg.id) and stream in corpus.streams(seg.id):
            pose = corpus.pose(seg.id, stream)
            skel = canonical_to_kinect(gesture_slice(pose, seg.start, g.start, g.end))
        words = [[w.text, round(w.start, 3), round(w.end, 3)] for w in seg.words
                 if w.end > g.start and w.start < g.end]
        out["vid_id"].append(seg.video)
        out["gesture_id"].append(f"{seg.id}_{idx}")
        out["gesture_type"].append(g.type)
        out["start_frame_no"].append(int(round(g.start * FPS)))
        out["end_frame_no"].append(int(round(g.end * FPS)))
        out["text"].append(seg.text)
        out["remark"].append(" ".join(g.words) if g.type == "Imagistic" else "")
        out["word_timestamp"].append(words)
        out["skeletons"].append(skel.astype(np.float32))
    return out


def write_ted_gesture_type(path, data: dict[str, list]) -> None:
    with open(path, "wb") as f:
        pickle.dump(data, f, protocol=4)
