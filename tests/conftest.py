import os
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
REALDATA = ROOT.parent / "shared" / "realdata"

# Offline everywhere: models load from local paths only.
os.environ.setdefault("HF_HUB_OFFLINE", "1")
os.environ.setdefault("TRANSFORMERS_OFFLINE", "1")
os.environ.setdefault("HF_DATASETS_OFFLINE", "1")


@pytest.fixture
def realdata() -> Path:
    if not REALDATA.is_dir():
        pytest.skip(f"../shared/realdata is absent ({REALDATA}): real-sample tests need it")
    return REALDATA


def build_tiny_corpus(path, n_segments=3, fps=25.0, seed=0):
    """A small corpus artifact with 3D poses and one gesture of each type per segment (for stage tests)."""
    import numpy as np

    from tgt_dataset.artifacts import artifact_writer
    from tgt_dataset.corpus import CorpusData, write_corpus
    from tgt_dataset.records import GestureAnnotation, PoseSequence, Segment, WordTiming

    rng = np.random.default_rng(seed)
    segs, poses, gestures = [], {}, []
    splits = ["train", "val", "test"]
    for i in range(n_segments):
        sid = f"vid{i}_0"
        words = tuple(WordTiming(w, 0.5 * k, 0.5 * k + 0.4) for k, w in enumerate("we built a big wall here".split()))
        segs.append(Segment(sid, f"vid{i}", f"spk{i}", 0.0, 3.0, words, splits[i % 3]))
        t = np.arange(int(3 * fps)) / fps
        pos = rng.normal(0, 0.02, size=(len(t), 13, 3)).astype(np.float32) + np.linspace(0, 0.6, 13)[None, :, None]
        poses[sid] = {"3d": PoseSequence(pos, fps, "canonical", "root_rel_m")}
        gestures += [
            GestureAnnotation(sid, 0.0, 1.0, "Beat", id=f"{sid}_0", source="ground_truth"),
            GestureAnnotation(sid, 1.0, 2.0, "Imagistic", words=("big", "wall"), id=f"{sid}_1", concept="big",
                              source="ground_truth"),
            GestureAnnotation(sid, 2.0, 3.0, "No-Gesture", id=f"{sid}_2", source="ground_truth"),
        ]
    with artifact_writer(path, "test") as w:
        write_corpus(w, CorpusData(segs, poses, gestures))
    return path


@pytest.fixture
def tiny_corpus(tmp_path):
    return build_tiny_corpus(tmp_path / "tiny_corpus")
