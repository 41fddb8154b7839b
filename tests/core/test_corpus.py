import numpy as np
import pandas as pd
import pytest

from tgt_dataset.artifacts import artifact_writer
from tgt_dataset.corpus import CorpusData, read_corpus, write_corpus
from tgt_dataset.errors import InputError, TgtError
from tgt_dataset.records import GestureAnnotation, PoseSequence, Segment, WordTiming
from tgt_dataset.validate import validate_artifact


def make_corpus(path, n_frames=50):
    words = (WordTiming("hello", 0.1, 0.5), WordTiming("big", 0.6, 1.0), WordTiming("world", 1.1, 1.8))
    seg = Segment(id="v1_0", video="v1", speaker="s1", start=0.0, end=2.0, words=words, split="train")
    pos = np.random.default_rng(0).normal(size=(n_frames, 13, 3)).astype(np.float32)
    pos[3, 2] = np.nan
    seq = PoseSequence(pos, fps=25, skeleton="canonical", space="root_rel_m",
                       confidence=np.ones((n_frames, 13), np.float32))
    g = GestureAnnotation(segment="v1_0", start=0.5, end=1.2, type="Imagistic", words=("big",), id="v1_0_0",
                          concept="big", source="ground_truth")
    with artifact_writer(path, "test") as w:
        write_corpus(w, CorpusData(segments=[seg], poses={"v1_0": {"3d": seq}}, gestures=[g]))
    return pos


def test_corpus_roundtrip(tmp_path):
    pos = make_corpus(tmp_path / "c")
    c = read_corpus(tmp_path / "c")
    assert c.segment_ids == ["v1_0"]
    seg = c.segment("v1_0")
    assert [w.text for w in seg.words] == ["hello", "big", "world"] and seg.text == "hello big world"
    p = c.pose("v1_0", "3d")
    np.testing.assert_array_equal(p.positions, pos)
    assert p.fps == 25 and p.skeleton == "canonical" and p.space == "root_rel_m"
    assert np.isnan(p.positions[3, 2]).all()
    (g,) = c.gestures()
    assert g.type == "Imagistic" and g.words == ("big",) and g.concept == "big"
    assert validate_artifact(tmp_path / "c") == []
    data = c.load()
    assert data.segments[0] == seg


def test_missing_stream_and_segment_errors(tmp_path):
    make_corpus(tmp_path / "c")
    c = read_corpus(tmp_path / "c")
    with pytest.raises(InputError, match="no pose stream '2d'"):
        c.pose("v1_0", "2d")
    with pytest.raises(TgtError, match="no segment 'nope'"):
        c.segment("nope")


def test_reader_names_file_and_record_on_broken_tables(tmp_path):
    make_corpus(tmp_path / "c")
    g = pd.read_parquet(tmp_path / "c" / "gestures.parquet")
    g.loc[0, "type"] = "Deictic"
    g.to_parquet(tmp_path / "c" / "gestures.parquet")
    with pytest.raises(InputError, match=r"gestures\.parquet: record 0: unknown type 'Deictic'"):
        read_corpus(tmp_path / "c")


def test_validate_reports_changed_and_missing_files(tmp_path):
    make_corpus(tmp_path / "c")
    (tmp_path / "c" / "poses" / "v1_0.npz").write_bytes(b"garbage")
    problems = validate_artifact(tmp_path / "c")
    assert any("checksum differs" in p for p in problems)
    assert any("not a readable npz" in p for p in problems)


def test_pose_sequence_checks_shapes():
    with pytest.raises(TgtError, match="frames, joints"):
        PoseSequence(np.zeros((5, 3)), fps=25, skeleton="canonical", space="root_rel_m")
    with pytest.raises(TgtError, match="unknown space"):
        PoseSequence(np.zeros((5, 3, 3)), fps=25, skeleton="canonical", space="world")
