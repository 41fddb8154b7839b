"""A tiny study: a 4-segment corpus with speech and lifelike motion, two `tgt generate`-style systems beside the
ground truth, exported at 48 px (a few seconds of video), answered by simulated raters."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from tgt_dataset.artifacts import artifact_writer
from tgt_dataset.corpus import CorpusData, write_corpus
from tgt_dataset.records import PoseSequence, Segment, WordTiming

FPS = 25.0
SECONDS = 2.0
WORDS = "we built a big wall".split()


def lifelike(n: int, amplitude: float, freq: float, phase: float) -> np.ndarray:
    """(n, 13, 3) canonical upper body at rest with both forearms swinging."""
    from evaluation.study.render import figure_bone_lengths
    from library_build.generate import rest_pose

    rest = rest_pose(figure_bone_lengths())
    t = np.arange(n) / FPS
    m = np.repeat(rest[None], n, axis=0).astype(np.float64)
    for wrist, elbow, s in ((7, 6, 1.0), (10, 9, -1.0)):
        m[:, wrist, 1] += amplitude * np.sin(2 * np.pi * freq * t + phase)
        m[:, wrist, 2] += amplitude * (1 + np.cos(2 * np.pi * freq * t + phase)) / 2
        m[:, elbow, 0] += s * amplitude * 0.3 * np.sin(2 * np.pi * freq * t)
    return m.astype(np.float32)


def build_study_inputs(root: Path, n_segments: int = 4) -> dict:
    import soundfile as sf

    root.mkdir(parents=True, exist_ok=True)
    n = int(SECONDS * FPS)
    segs, poses = [], {}
    audio = root / "audio"
    audio.mkdir(exist_ok=True)
    for i in range(n_segments):
        sid = f"talk{i}_0"
        words = tuple(WordTiming(w, 0.35 * k, 0.35 * k + 0.3) for k, w in enumerate(WORDS))
        segs.append(Segment(sid, f"talk{i}", f"spk{i}", 0.0, SECONDS, words, "test"))
        poses[sid] = {"3d": PoseSequence(lifelike(n, 0.12, 0.8 + 0.1 * i, i), FPS, "canonical", "root_rel_m")}
        sr = 16000
        tt = np.arange(int(SECONDS * sr)) / sr
        sf.write(str(audio / f"talk{i}.wav"), (0.2 * np.sin(2 * np.pi * (180 + 20 * i) * tt)).astype(np.float32), sr)
    with artifact_writer(root / "corpus", "test") as w:
        write_corpus(w, CorpusData(segs, poses, []))
    systems = {}
    for name, amp, freq in (("lively", 0.25, 1.6), ("calm", 0.02, 0.3)):
        folder = root / name
        for i, s in enumerate(segs):
            (folder / s.id).mkdir(parents=True, exist_ok=True)
            np.savez(folder / s.id / "motion.npz", positions=lifelike(n + 12, amp, freq, 0.5 * i), fps=np.array(FPS))
        systems[name] = folder
    return {"corpus": root / "corpus", "audio_dir": audio, "systems": systems}


def export_args(inputs: dict, out: Path, design: str = "parallel", extra=(), segments: int = 4) -> list[str]:
    systems = ",".join(["ground_truth"] + [f"{k}:{v}" for k, v in inputs["systems"].items()])
    return ["study", "export", f"corpus={inputs['corpus']}", f"audio_dir={inputs['audio_dir']}",
            f"systems=[{systems}]", f"segments={segments}", "sessions=3", "size=48", f"design={design}", f"out={out}",
            f"work={out.parent}", *extra]


@pytest.fixture(scope="session")
def study_inputs(tmp_path_factory):
    return build_study_inputs(tmp_path_factory.mktemp("study_inputs"))


@pytest.fixture(scope="session")
def parallel_study(study_inputs, tmp_path_factory):
    from tgt_dataset.cli import run

    out = tmp_path_factory.mktemp("parallel") / "study"
    run(export_args(study_inputs, out))
    return out
