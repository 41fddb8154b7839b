"""The corpus checks `tgt validate` gained for ingested corpora."""

import subprocess
import sys

from dataclasses import replace

import numpy as np

from tgt_dataset.artifacts import artifact_writer
from tgt_dataset.corpus import segments_frame, write_corpus
from tgt_dataset.records import PoseSequence, WordTiming
from tgt_dataset.testing import tiny_corpus_data, with_streams
from tgt_dataset.validate import validate_artifact


def _corpus(path, seq, words=None, fps=None):
    """A one-segment tiny corpus whose only stream is the 2D `seq` (and whose words are `words`, its declared
    pose rate `fps`, where given)."""
    data = with_streams(tiny_corpus_data(videos=1, streams=()), {"2d": seq})
    if words is not None:
        data.segments[0] = replace(data.segments[0], words=tuple(words))
    with artifact_writer(path, "test") as w:
        write_corpus(w, data)
        if fps:  # the segments table declares another rate than the stream's
            w.write_table("segments", segments_frame(data.segments, data.poses, {data.segments[0].id: fps}))


def test_zeros_unknown_skeleton_confidence_order_and_fps(tmp_path):
    pos = np.full((10, 25, 2), 100.0, np.float32)
    pos[3, 4] = 0.0  # a missing joint written as a position
    conf = np.ones((10, 25), np.float32)
    conf[2, 2] = 1.5
    _corpus(tmp_path / "a", PoseSequence(pos, 25, "openpose_body25", "image_px", confidence=conf),
            words=[WordTiming("b", 0.2, 0.3), WordTiming("a", 0.1, 0.2)], fps=30.0)
    problems = "\n".join(validate_artifact(tmp_path / "a"))
    assert "exactly (0, 0) (first: frame 3 joint 4)" in problems
    assert "confidences outside [0, 1]" in problems
    assert "word 1 ('a') starts before" in problems
    assert "fps 30 but its pose streams run at [25.0]" in problems
    _corpus(tmp_path / "b", PoseSequence(np.zeros((4, 3, 3), np.float32), 25, "no_such_rig", "root_rel_m"))
    assert any("neither registered nor defined" in p for p in validate_artifact(tmp_path / "b"))


def test_bvh_skeleton_travels_with_the_corpus(real, tmp_path):
    """A fresh process that never read the BVH file validates (and maps) its registered rig."""
    from tgt_dataset.ingest.common import IngestParams
    from tgt_dataset.ingest.stage import ingest

    out = tmp_path / "bvh"
    ingest("bvh", real / "mocap" / "dme_blender_example.bvh", out, IngestParams("bvh"))
    code = ("import sys; from tgt_dataset.validate import validate_artifact; "
            "from tgt_dataset.corpus import read_corpus; "
            "from tgt_dataset.skeleton_store import register_corpus_skeletons; "
            "from tgt_dataset.skeletons import to_canonical; "
            f"p = validate_artifact({str(out)!r}); assert p == [], p; "
            f"c = read_corpus({str(out)!r}); register_corpus_skeletons(c.path); "
            "s = c.pose('dme_blender_example', '3d_native'); print(to_canonical(s.positions, s.skeleton).shape)")
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr
    assert r.stdout.strip() == "(278, 13, 3)"
