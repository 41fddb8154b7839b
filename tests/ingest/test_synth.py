"""The synthetic corpus through the same adapters: its OpenPose JSON gives back its true 2D where the
detector added no noise, and the synthetic corpus's own detector stream exactly."""

import json
from pathlib import Path

import numpy as np
import pytest

from tgt_dataset.corpus import read_corpus
from tgt_dataset.ingest.common import IngestParams
from tgt_dataset.ingest.stage import ingest
from tgt_dataset.validate import validate_artifact

HAVE_SYNTH = (Path(__file__).resolve().parents[2] / "tgt_dataset" / "synth" / "stage.py").is_file()
pytestmark = pytest.mark.skipif(not HAVE_SYNTH, reason="tgt synth (tgt_dataset/synth/stage.py) is not in this checkout")


@pytest.fixture(scope="module")
def synth(tmp_path_factory):
    from tgt_dataset.synth.stage import make_synth_corpus

    root = tmp_path_factory.mktemp("synth") / "out"
    # jitter, slow bias and blur off: where a joint is detected and not swapped it is the true projection
    make_synth_corpus(root, talks=2, seed=1, clips_per_talk=2, progress=False,
                      detector={"jitter": 0.0, "bias": 0.0, "blur": 0.0, "p_extra_talk": 1.0, "extra_frames": 0.3})
    out = root.parent / "ingested"
    summary = ingest("synth", root, out, IngestParams("synth"), workers=1)
    return root, out, summary


def test_segments_words_gestures_match_the_synthetic_corpus(synth):
    root, out, summary = synth
    assert validate_artifact(out) == []
    ours, theirs = read_corpus(out), read_corpus(root / "corpus")
    assert sorted(ours.segment_ids) == sorted(theirs.segment_ids) and summary.rejected == 0
    for sid in theirs.segment_ids:
        a, b = ours.segment(sid), theirs.segment(sid)
        assert (a.video, a.speaker, a.split, a.text) == (b.video, b.speaker, b.split, b.text)
        assert a.start == pytest.approx(b.start) and a.end == pytest.approx(b.end)
        np.testing.assert_allclose([(w.start, w.end) for w in a.words], [(w.start, w.end) for w in b.words])
    ga = sorted((g.id, g.type, g.start, g.end, g.words, g.concept) for g in ours.gestures())
    gb = sorted((g.id, g.type, g.start, g.end, g.words, g.concept) for g in theirs.gestures())
    assert ga == gb and all(g.source == "ground_truth" for g in ours.gestures())


def test_detector_stream_is_read_back_exactly_despite_extra_people(synth):
    root, out, _ = synth
    ours, theirs = read_corpus(out), read_corpus(root / "corpus")
    for sid in theirs.segment_ids:
        a, b = ours.pose(sid, "2d"), theirs.pose(sid, "2d")
        assert a.skeleton == b.skeleton == "openpose_body25" and a.fps == b.fps == 25.0 and a.start == b.start
        np.testing.assert_array_equal(a.positions, b.positions)  # NaN in the same places
        np.testing.assert_array_equal(a.confidence, b.confidence)


def test_matches_true_2d_where_no_noise_was_added(synth):
    root, out, _ = synth
    ours = read_corpus(out)
    talks = {t["video"]: t for t in json.loads((root / "truth" / "talks.json").read_text())["talks"]}
    compared = 0
    for seg in ours.segments():
        truth = np.load(root / "truth" / "pose2d_clean" / f"{seg.video}.npz")
        clip = next(c for c in talks[seg.video]["clips"] if c["segment"] == seg.id)
        f0, f1 = clip["start_frame"], clip["end_frame"]
        p = ours.pose(seg.id, "2d").positions
        ok = (~np.isnan(p).any(-1) & truth["in_frame"][f0:f1] & ~truth["swapped"][f0:f1, None]
              & (truth["speaker_slot"][f0:f1, None] >= 0))
        np.testing.assert_allclose(p[ok], truth["body25"][f0:f1][ok], atol=1e-3)
        upper = [0, 1, 2, 3, 5, 6]  # nose, neck, shoulders, elbows: detected in most frames
        assert ok[:, upper].mean() > 0.8
        compared += int(ok.sum())
    assert compared > 5000


def test_synthetic_pickles_through_the_pickle_adapters(synth):
    root, out, _ = synth
    theirs = read_corpus(root / "corpus")
    y = ingest("yoon", root / "pickles", out.parent / "yoon", IngestParams("yoon"), workers=1)
    yc = read_corpus(out.parent / "yoon")
    assert y.segments == len(theirs) and validate_artifact(out.parent / "yoon") == []
    by_start = {round(s.start, 3): s for s in theirs.segments()}
    for seg in yc.segments():
        t = by_start[round(seg.start, 3)]
        assert seg.end == pytest.approx(t.end) and seg.split == t.split and seg.text == t.text
        np.testing.assert_allclose([w.start for w in seg.words], [w.start for w in t.words], atol=1e-3)
        p, q = yc.pose(seg.id, "2d"), theirs.pose(t.id, "2d")
        assert p.skeleton == "yoon_8" and p.n_frames == q.n_frames
        np.testing.assert_allclose(p.positions, q.positions[:, [0, 1, 2, 3, 4, 5, 6, 7]], atol=1e-3)
    g = ingest("ted_gesture_type", root / "pickles" / "ted_gesture_type.pickle", out.parent / "tgt",
               IngestParams("ted_gesture_type"), workers=1)
    gc = read_corpus(out.parent / "tgt")
    assert g.gestures == len(theirs.gestures()) and validate_artifact(out.parent / "tgt") == []
    truth = {x.id: x for x in theirs.gestures()}
    for x in gc.gestures():
        t = truth[x.id]
        assert x.type == t.type and x.words == t.words and x.start == pytest.approx(t.start, abs=0.021)
    some = gc.segment_ids[0]
    assert gc.pose(some, "3d_native").skeleton == "kinect_v2" and gc.pose(some, "3d").space == "root_rel_m"
