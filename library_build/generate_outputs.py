"""Write a generated Motion to the files robot and avatar tools open (into one atomic output folder):

motion.npz (canonical 3D, fps, per-frame types), motion_kinect.csv (Kinect-25 for LabanEditor), score.laban.json
(LabanEditor JSON), score.gesturebot.json (gestureBot keyframe list), motion.bvh (joint rotations), speech.wav
+ words.json, plan.json (which word got which type and which library entry), motion.rrd (rerun: motion,
audio, words, types), motion.mp4 (stick figure with the audio)."""

from __future__ import annotations

import json

import numpy as np

from tgt_dataset.artifacts import ArtifactWriter
from tgt_dataset.export.bvh import write_bvh
from tgt_dataset.export.kinect_csv import kinect_csv_text
from tgt_dataset.motion.keyframes import total_keyframes
from tgt_dataset.motion.laban import labanotation_from_positions
from tgt_dataset.motion.scores import score_from_frames, score_text
from tgt_dataset.skeletons import CANONICAL
from tgt_dataset.write_errors import write_sound

from .generate import Motion


def motion_score(motion: Motion, name: str = "generated"):
    """Labanotation score of the generated motion: the "total" keyframes of both wrists."""
    return positions_score(motion.positions, motion.fps, name)


def positions_score(p: np.ndarray, fps: float, name: str = "generated"):
    """The robot's score of any (T, 13, 3) canonical motion (a study's robot figure plays every system's so)."""
    times_ms = np.arange(len(p)) * 1000.0 / fps
    kf = total_keyframes(p[:, CANONICAL.index("l_wrist")], p[:, CANONICAL.index("r_wrist")], times_ms,
                         include_first=True)
    codes = labanotation_from_positions(p, "canonical")
    return score_from_frames(name, codes, times_ms, kf)


def write_outputs(writer: ArtifactWriter, motion: Motion, *, video: bool = True, recording: bool = True) -> dict:
    """-> {kind: relative path} of everything written."""
    from tgt_dataset.speech.tts import write_word_timings_json

    files = {}
    types = motion.frame_types
    writer.write_npz("motion.npz", {"positions": motion.positions, "fps": np.array(motion.fps),
                                    "frame_types": np.array(types), "joints": np.array(CANONICAL.joint_names)})
    files["npz"] = "motion.npz"
    writer.file("motion_kinect.csv").write_text(kinect_csv_text(motion.positions, motion.fps))
    files["kinect_csv"] = "motion_kinect.csv"
    score = motion_score(motion)
    writer.file("score.laban.json").write_text(score_text(score, "laban_json"))
    writer.file("score.gesturebot.json").write_text(score_text(score, "gesturebot"))
    files["laban_json"], files["gesturebot"] = "score.laban.json", "score.gesturebot.json"
    write_bvh(writer.file("motion.bvh"), motion.positions, motion.fps)
    files["bvh"] = "motion.bvh"
    wav = None
    sp = motion.speech
    if sp.audio is not None:
        wav = writer.file("speech.wav")
        write_sound(wav, np.asarray(sp.audio, np.float32), sp.sample_rate)
        files["wav"] = "speech.wav"
    write_word_timings_json(writer.file("words.json"), sp.words, sp.sample_rate or None, sp.duration)
    files["words"] = "words.json"
    plan = {"method": motion.method, "fps": motion.fps, "duration": motion.duration,
            "words": [{"word": w.text, "start": w.start, "end": w.end, "type": t}
                      for w, t in zip(sp.words, motion.word_types)],
            "spans": motion.plan}
    writer.write_json("plan.json", plan)
    files["plan"] = "plan.json"
    if recording:
        from tgt_dataset.qa.motion_recording import write_motion_recording

        write_motion_recording(writer.file("motion.rrd"), motion.positions, motion.fps, words=sp.words,
                               spans=motion.plan, wav=wav, text=" ".join(w.text for w in sp.words),
                               name=f"generate/{motion.method}")
        files["rerun"] = "motion.rrd"
    if video:
        from tgt_dataset.export.video import write_stick_video

        captions = [""] * len(motion.positions)
        for w in sp.words:
            for f in range(int(w.start * motion.fps), min(int(w.end * motion.fps) + 1, len(captions))):
                captions[f] = w.text
        write_stick_video(writer.file("motion.mp4"), motion.positions, motion.fps, wav=wav, captions=captions,
                          types=types)
        files["mp4"] = "motion.mp4"
    writer.counts.update(frames=int(len(motion.positions)), words=len(sp.words), spans=len(motion.plan))
    return files


def plan_summary(motion: Motion) -> str:
    return json.dumps([{k: p[k] for k in ("type", "library", "entry_id") if k in p} for p in motion.plan])
