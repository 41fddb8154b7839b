"""Files of the synthetic corpus: per-talk files (OpenPose JSON, WAV, word timings, true poses, corpus pose
shards, optional stick-figure video) written by the talk's worker, and the corpus-wide pickles."""

from __future__ import annotations

import pickle
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..artifacts import save_npz
from ..corpus import pose_arrays
from ..records import GestureAnnotation, Segment
from ..speech.tts import Speech, write_wav, write_word_timings_json
from .detector import BODY25, openpose_json
from .talk import (Talk, crowd_clip, gesture_annotations, gesture_rows, gesture_type_entries, phase_rows,
                   segment_poses, segment_record, talk_info, word_rows, yoon_clip)

GESTURE_TYPE_KEYS = ("vid_id", "gesture_id", "gesture_type", "start_frame_no", "end_frame_no", "text", "remark",
                     "word_timestamp", "skeletons")


@dataclass
class TalkSummary:
    """What the corpus-wide writers need from one talk (small, except the skeletons for the pickles)."""

    index: int
    video: str
    speaker: str
    n_frames: int
    segments: list[Segment]  # split filled in later
    gestures: list[GestureAnnotation]
    gesture_rows: list[dict]
    word_rows: list[dict]
    phase_rows: list[dict]
    info: dict
    yoon_clips: list[dict]
    gesture_type: list[dict]
    crowd_clips: list[dict]
    segment_fps: dict[str, float] = field(default_factory=dict)


def write_openpose(talk: Talk, root: Path) -> int:
    d = root / "openpose" / talk.video
    d.mkdir(parents=True, exist_ok=True)
    for f, people in enumerate(talk.detections.people):
        (d / f"{talk.video}_{f:012d}_keypoints.json").write_text(openpose_json(people))
    return len(talk.detections.people)


def write_stick_video(talk: Talk, path: Path, scale: float) -> None:
    """An mp4 of the noise-free BODY_25 stick figure (what annotators would watch in place of the video)."""
    import cv2

    w, h = int(round(talk.camera.width * scale)), int(round(talk.camera.height * scale))
    w, h = w - w % 2, h - h % 2
    path.parent.mkdir(parents=True, exist_ok=True)
    vw = cv2.VideoWriter(str(path), cv2.VideoWriter_fourcc(*"mp4v"), talk.fps, (w, h))
    if not vw.isOpened():
        raise RuntimeError(f"opencv cannot write {path} (mp4v codec unavailable)")
    bones = [(j, p) for j, p in enumerate(BODY25.parents) if p >= 0 and j < 19 and j not in (10, 11, 13, 14)]
    try:
        for f in range(talk.n_frames):
            img = np.full((h, w, 3), 235, np.uint8)
            pts = np.round(talk.clean2d[f] * scale).astype(int)
            for j, p in bones:
                cv2.line(img, tuple(map(int, pts[j])), tuple(map(int, pts[p])), (40, 40, 40), max(1, int(3 * scale)),
                         cv2.LINE_AA)
            head = 0.5 * (talk.clean2d[f, 17] + talk.clean2d[f, 18]) * scale
            r = int(max(2, 0.6 * np.linalg.norm(talk.clean2d[f, 17] - talk.clean2d[f, 18]) * scale))
            cv2.circle(img, (int(round(head[0])), int(round(head[1]))), r, (40, 40, 40), max(1, int(2 * scale)),
                       cv2.LINE_AA)
            vw.write(img)
    finally:
        vw.release()


def write_talk(talk: Talk, root: Path, corpus_root: Path, video: bool = False, video_scale: float = 0.5) -> TalkSummary:
    root, corpus_root = Path(root), Path(corpus_root)
    write_openpose(talk, root)
    words = [w for c in talk.clips for w in c.words]
    speech = Speech(talk.pcm.astype(np.float32) / 32768.0, talk.sample_rate, words)
    write_wav(root / "audio" / f"{talk.video}.wav", speech)
    write_word_timings_json(root / "words" / f"{talk.video}.json", words, talk.sample_rate,
                            duration=talk.n_frames / talk.fps)
    cam = talk.camera
    in_frame = ((talk.clean2d[..., 0] >= 0) & (talk.clean2d[..., 0] < cam.width)
                & (talk.clean2d[..., 1] >= 0) & (talk.clean2d[..., 1] < cam.height))
    (root / "truth" / "pose2d_clean").mkdir(parents=True, exist_ok=True)
    (root / "truth" / "pose3d").mkdir(parents=True, exist_ok=True)
    save_npz(root / "truth" / "pose2d_clean" / f"{talk.video}.npz", {
        "body25": talk.clean2d.astype(np.float32), "canonical": talk.canonical2d.astype(np.float32),
        "in_frame": in_frame, "K": cam.K, "R": cam.R, "t": cam.t, "root": talk.root.astype(np.float32),
        "swapped": talk.detections.swapped, "speaker_slot": talk.detections.speaker_slot})
    save_npz(root / "truth" / "pose3d" / f"{talk.video}.npz", {
        "canonical": talk.motion.canonical.astype(np.float32), "body25": talk.motion.body25.astype(np.float32),
        "root": talk.root.astype(np.float32)})
    (corpus_root / "poses").mkdir(parents=True, exist_ok=True)
    fps = {}
    for c in talk.clips:
        sid = talk.segment_id(c)
        arrays = {}
        for stream, seq in segment_poses(talk, c).items():
            arrays.update(pose_arrays(stream, seq))
        save_npz(corpus_root / "poses" / f"{sid}.npz", arrays)
        fps[sid] = talk.fps
    if video:
        write_stick_video(talk, root / "video" / f"{talk.video}.mp4", video_scale)
    return TalkSummary(
        index=talk.index, video=talk.video, speaker=talk.speaker.id, n_frames=talk.n_frames,
        segments=[segment_record(talk, c, "") for c in talk.clips], gestures=gesture_annotations(talk),
        gesture_rows=gesture_rows(talk), word_rows=word_rows(talk), phase_rows=phase_rows(talk),
        info=talk_info(talk), yoon_clips=[yoon_clip(talk, c) for c in talk.clips],
        gesture_type=gesture_type_entries(talk), crowd_clips=[crowd_clip(talk, c) for c in talk.clips],
        segment_fps=fps)


def dump_pickle(path: Path, obj) -> None:
    """Pickle without memoisation (`fast` mode), so the bytes depend only on the values, not on which equal
    strings happen to be the same Python object (that differs between a process pool and one process)."""
    path.parent.mkdir(parents=True, exist_ok=True)
    with open(path, "wb") as f:
        p = pickle.Pickler(f, protocol=4)
        p.fast = True
        p.dump(obj)


def write_pickles(root: Path, summaries: list[TalkSummary], split_of: dict[str, str]) -> dict[str, int]:
    """Yoon's ted_gesture_dataset_{train,val,test}.pickle and the TED Gesture-Type pickle."""
    counts = {}
    for split in ("train", "val", "test"):
        videos = [{"vid": s.video, "clips": s.yoon_clips} for s in summaries if split_of[s.video] == split]
        dump_pickle(root / "pickles" / f"ted_gesture_dataset_{split}.pickle", videos)
        counts[f"yoon_{split}_clips"] = sum(len(v["clips"]) for v in videos)
    gt = {k: [] for k in GESTURE_TYPE_KEYS}
    for s in summaries:
        for e in s.gesture_type:
            for k in GESTURE_TYPE_KEYS:
                gt[k].append(e[k])
    dump_pickle(root / "pickles" / "ted_gesture_type.pickle", gt)
    counts["gesture_type_entries"] = len(gt["vid_id"])
    return counts
