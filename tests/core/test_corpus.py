import numpy as np
import pandas as pd
import pytest

from tgt_dataset.corpus import read_corpus
from tgt_dataset.errors import InputError, TgtError
from tgt_dataset.records import PoseSequence
from tgt_dataset.testing import tiny_corpus, tiny_corpus_data, write_corpus_artifact
from tgt_dataset.validate import validate_artifact


def _fields(g):
    return g.id, g.segment, g.start, g.end, g.type, g.words, g.concept, g.source  # agreement NaN != NaN


def test_corpus_roundtrip(tmp_path):
    """What the writer was given is what the reader gives back: segments, words, gestures, both streams (the
    frames with a missing wrist NaN in 3D, confidence 0 in 2D)."""
    data = tiny_corpus_data(videos=2, streams=("3d", "2d"), missing_every=4)
    write_corpus_artifact(tmp_path / "c", data)
    c = read_corpus(tmp_path / "c")
    assert c.segment_ids == [s.id for s in data.segments]
    for want in data.segments:
        seg = c.segment(want.id)
        assert seg == want and seg.text == " ".join(w.text for w in want.words)
        for stream, sent in data.poses[want.id].items():
            p = c.pose(want.id, stream)
            np.testing.assert_array_equal(p.positions, sent.positions)  # NaN where they were NaN
            assert (p.fps, p.skeleton, p.space, p.start) == (sent.fps, sent.skeleton, sent.space, sent.start)
            if sent.confidence is None:
                assert p.confidence is None
            else:
                np.testing.assert_array_equal(p.confidence, sent.confidence)
        assert np.isnan(c.pose(want.id, "3d").positions[::4, 7]).all()
        assert (c.pose(want.id, "2d").confidence[::4, 7] == 0).all()
    assert [_fields(g) for g in c.gestures()] == [_fields(g) for g in data.gestures]
    assert {g.type for g in c.gestures()} == {"Beat", "Imagistic", "No-Gesture"}
    assert all(g.words for g in c.gestures() if g.type == "Imagistic")
    assert validate_artifact(tmp_path / "c") == []
    assert c.load().segments == data.segments


def test_missing_stream_and_segment_errors(tmp_path):
    c = read_corpus(tiny_corpus(tmp_path / "c", videos=1))  # 3D only
    with pytest.raises(InputError, match="no pose stream '2d'"):
        c.pose(c.segment_ids[0], "2d")
    with pytest.raises(TgtError, match="no segment 'nope'"):
        c.segment("nope")


def test_reader_names_file_and_record_on_broken_tables(tmp_path):
    tiny_corpus(tmp_path / "c", videos=1)
    g = pd.read_parquet(tmp_path / "c" / "gestures.parquet")
    g.loc[0, "type"] = "Deictic"
    g.to_parquet(tmp_path / "c" / "gestures.parquet")
    with pytest.raises(InputError, match=r"gestures\.parquet: record 0: unknown type 'Deictic'"):
        read_corpus(tmp_path / "c")


def test_validate_reports_changed_and_missing_files(tmp_path):
    tiny_corpus(tmp_path / "c", videos=1)
    (tmp_path / "c" / "poses" / "talk0_0.npz").write_bytes(b"garbage")
    problems = validate_artifact(tmp_path / "c")
    assert any("checksum differs" in p for p in problems)
    assert any("not a readable npz" in p for p in problems)


def test_pose_sequence_checks_shapes():
    with pytest.raises(TgtError, match="frames, joints"):
        PoseSequence(np.zeros((5, 3)), fps=25, skeleton="canonical", space="root_rel_m")
    with pytest.raises(TgtError, match="unknown space"):
        PoseSequence(np.zeros((5, 3, 3)), fps=25, skeleton="canonical", space="world")
