"""Every real sample through `ingest` into a corpus: counts, times in seconds, fps and skeleton recorded."""

import numpy as np
import pytest

from tgt_dataset.corpus import read_corpus
from tgt_dataset.ingest.common import IngestParams
from tgt_dataset.ingest.stage import ingest
from tgt_dataset.validate import validate_artifact


def _run(tmp_path, source, path, name=None, **kw):
    out = tmp_path / (name or source)
    s = ingest(source, path, out, IngestParams(source, **kw), workers=1)
    assert validate_artifact(out) == []
    return s, read_corpus(out)


def test_signer(real, tmp_path):
    s, c = _run(tmp_path, "openpose", real / "openpose" / "signer_body25_face_hands")
    assert (s.segments, s.frames, s.words, s.rejected) == (1, 9, 0, 0)
    (sid,) = c.segment_ids
    poses = c.poses(sid)
    assert sorted(poses) == ["2d", "face2d", "hands2d"]
    assert poses["2d"].positions.shape == (9, 25, 2) and poses["2d"].skeleton == "openpose_body25"
    assert poses["face2d"].positions.shape == (9, 70, 2) and poses["face2d"].skeleton == "openpose_face70"
    assert poses["hands2d"].positions.shape == (9, 42, 2) and poses["hands2d"].skeleton == "openpose_hands42"
    assert all(p.fps == 25.0 and p.space == "image_px" for p in poses.values())
    seg = c.segment(sid)
    assert seg.start == 0.0 and seg.end == pytest.approx(9 / 25)
    assert c.segments_df["fps"].tolist() == [25.0]


def test_upper_body_at_24_fps(real, tmp_path):
    s, c = _run(tmp_path, "openpose", real / "openpose" / "upper_body_93_frames", fps=24.0)
    assert (s.segments, s.frames) == (1, 93)
    p = c.pose(c.segment_ids[0], "2d")
    assert p.fps == 24.0 and p.n_frames == 93 and c.segment(c.segment_ids[0]).end == pytest.approx(93 / 24)
    assert c.segments_df["fps"].tolist() == [24.0]


def test_kinect_bvh_h36m(real, tmp_path):
    s, c = _run(tmp_path, "kinect", real / "kinect_laban" / "captures")
    assert s.segments == 3 and set(c.streams("Ges01_wavehand")) == {"3d", "3d_native"}
    assert c.pose("Ges01_wavehand", "3d_native").skeleton == "kinect_v2"
    assert (c.segments_df["fps"] == 30.0).all()
    s, c = _run(tmp_path, "bvh", real / "mocap")
    assert s.segments == 2 and s.frames == 278 + 1064 and (c.segments_df["fps"] == 120.0).all()
    nat = c.pose("dme_blender_example", "3d_native")
    assert nat.positions.shape == (278, 31, 3) and nat.skeleton == "bvh_dme_blender_example"
    s, c = _run(tmp_path, "h36m", real / "mocap" / "h36m_format")
    assert s.segments == 9 and s.frames == 12


def test_word_timings_and_speech(real, tmp_path):
    s, c = _run(tmp_path, "gentle", real / "word_timings" / "gentle")
    assert (s.segments, s.frames, s.words) == (300, 0, 1681)
    seg = c.segment("dialog_ep_197_3_7")
    assert [w.text for w in seg.words] == ["Concave", "surfaces", "reflect", "light", "waves"]
    assert seg.words[0].start == pytest.approx(1.56)
    d = tmp_path / "speech"
    d.mkdir()
    (d / "arctic_a0007.json").write_text(
        '{"words": [{"word": "And", "start": 0.3, "end": 0.5}, {"word": "degree", "start": 3.2, "end": 3.7}]}')
    s, c = _run(tmp_path, "gentle", d / "arctic_a0007.json", "arctic", audio=str(real / "speech" / "arctic_a0007.wav"))
    seg = c.segment("arctic_a0007")
    assert seg.start == 0.0 and seg.end == pytest.approx(4.0)  # the audio's length
    import soundfile as sf

    audio, sr = sf.read(c.path / "audio" / "arctic_a0007.wav")
    assert sr == 16000 and len(audio) == 64000
    assert np.abs(audio).max() > 0.05
