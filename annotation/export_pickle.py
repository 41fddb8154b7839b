"""Gestures in the TED Gesture-Type release format (algorithms.md §1.1): one pickle holding a dict of nine
parallel lists.

  vid_id          YouTube id (our segment's video)
  gesture_id      `{vid}_{clipIdx}_{gestureIdx}`; the clip id is the part before the last `_`
  gesture_type    Beat | Imagistic | No-Gesture
  start_frame_no  first frame, video frames at 25 fps
  end_frame_no    end frame (exclusive: the gesture covers start_frame_no .. end_frame_no - 1), as
                  `tgt ingest` reads it back
  text            the clip's sentence
  remark          representative words joined by spaces (Imagistic only, else "")
  word_timestamp  [[word, start_s, end_s], ...] of the clip, seconds in the video
  skeletons       (frames, 25, 3) float32, Kinect v2 joint order and axes, frames at 25 fps (NaN where missing)

Where a segment id already has the form `{video}_{clipIdx}` it is the clip id; otherwise the clip index is
the segment's rank among its video's segments by start time.
"""

from __future__ import annotations

import pickle
import re
from pathlib import Path

import numpy as np

from tgt_dataset.records import GestureAnnotation, PoseSequence, Segment
from tgt_dataset.skeletons import canonical_to_kinect, to_canonical

RELEASE_FPS = 25.0
KEYS = ("vid_id", "gesture_id", "gesture_type", "start_frame_no", "end_frame_no", "text", "remark",
        "word_timestamp", "skeletons")


def clip_ids(segments: list[Segment]) -> dict[str, str]:
    """segment id -> release clip id `{vid}_{clipIdx}`."""
    out = {}
    by_video: dict[str, list[Segment]] = {}
    for s in segments:
        by_video.setdefault(s.video, []).append(s)
    for vid, segs in by_video.items():
        for k, s in enumerate(sorted(segs, key=lambda s: (s.start, s.id))):
            ok = re.fullmatch(re.escape(vid) + r"_\d+", s.id)
            out[s.id] = s.id if ok else f"{vid}_{k}"
    return out


def resample(positions: np.ndarray, fps: float, fps_out: float) -> np.ndarray:
    """Linear resampling in time of (T, J, D) positions (NaN stays NaN where a neighbour is NaN)."""
    if abs(fps - fps_out) < 1e-9 or len(positions) < 2:
        return positions
    t_in = np.arange(len(positions)) / fps
    t_out = np.arange(int(np.floor(t_in[-1] * fps_out + 1e-9)) + 1) / fps_out
    idx = np.clip(np.searchsorted(t_in, t_out, side="right") - 1, 0, len(t_in) - 2)
    w = ((t_out - t_in[idx]) * fps)[:, None, None]
    return ((1 - w) * positions[idx] + w * positions[idx + 1]).astype(np.float32)


def gesture_skeleton(seq: PoseSequence | None, seg: Segment, g: GestureAnnotation) -> np.ndarray:
    """The gesture's frames of a 3D stream as Kinect-25 at 25 fps (empty (0, 25, 3) without a 3D stream)."""
    if seq is None or seq.dims != 3:
        return np.zeros((0, 25, 3), np.float32)
    pos = seq.positions if seq.skeleton == "canonical" else to_canonical(seq.positions, seq.skeleton)
    pos = resample(pos, seq.fps, RELEASE_FPS)
    t0 = seq.start  # stream start, seconds in the video
    a = max(0, int(round((g.start - t0) * RELEASE_FPS)))
    b = min(len(pos), int(round((g.end - t0) * RELEASE_FPS)))
    return canonical_to_kinect(pos[a:b]) if b > a else np.zeros((0, 25, 3), np.float32)


def release_dict(segments: list[Segment], gestures: list[GestureAnnotation], poses: dict[str, PoseSequence | None]) -> dict:
    """The nine parallel lists for `gestures` (poses: segment id -> its 3D stream or None)."""
    seg_by_id = {s.id: s for s in segments}
    cid = clip_ids(segments)
    out = {k: [] for k in KEYS}
    counter: dict[str, int] = {}
    for g in sorted(gestures, key=lambda g: (g.segment, g.start)):
        seg = seg_by_id[g.segment]
        k = counter.get(g.segment, 0)
        counter[g.segment] = k + 1
        out["vid_id"].append(seg.video)
        out["gesture_id"].append(f"{cid[seg.id]}_{k}")
        out["gesture_type"].append(g.type)
        out["start_frame_no"].append(int(round(g.start * RELEASE_FPS)))
        out["end_frame_no"].append(max(int(round(g.start * RELEASE_FPS)), int(round(g.end * RELEASE_FPS))))
        out["text"].append(seg.text)
        out["remark"].append(" ".join(g.words) if g.type == "Imagistic" else "")
        out["word_timestamp"].append([[w.text, round(w.start, 3), round(w.end, 3)] for w in seg.words])
        out["skeletons"].append(gesture_skeleton(poses.get(seg.id), seg, g))
    return out


def write_release_pickle(path, data: dict) -> Path:
    path = Path(path)
    with open(path, "wb") as f:
        pickle.dump(data, f, protocol=4)
    return path
