"""The TED Gesture-Type release format: the one writer, and a round trip through the reader."""

from __future__ import annotations

import numpy as np

from tgt_dataset.ingest.ted_gesture_type import KEYS, clip_ids, release_dict
from tgt_dataset.records import GestureAnnotation, PoseSequence, Segment, WordTiming
from tgt_dataset.timeseries import resample_rate


def test_clip_ids_keep_or_make_the_vid_clip_form():
    segs = [Segment("abc_003", "abc", "s", 10.0, 12.0), Segment("zz", "abc", "s", 1.0, 2.0),
            Segment("q-1", "xyz", "s", 0.0, 1.0)]
    ids = clip_ids(segs)
    assert ids == {"abc_003": "abc_003", "zz": "abc_0", "q-1": "xyz_0"}


def test_release_dict_frames_and_skeletons():
    seg = Segment("v_0", "v", "s", 2.0, 4.0, (WordTiming("big", 2.2, 2.6), WordTiming("wall", 2.7, 3.0)))
    pos = np.random.default_rng(0).normal(size=(50, 13, 3)).astype(np.float32)
    seq = PoseSequence(pos, 25.0, "canonical", "root_rel_m", start=2.0)
    g = [GestureAnnotation("v_0", 2.4, 3.2, "Imagistic", words=("big", "wall"), id="x"),
         GestureAnnotation("v_0", 3.2, 4.0, "Beat", id="y")]
    d = release_dict([seg], g, {"v_0": seq}.get)
    assert list(d) == list(KEYS)
    assert d["gesture_id"] == ["v_0_0", "v_0_1"] and d["vid_id"] == ["v", "v"]
    assert d["start_frame_no"] == [60, 80] and d["end_frame_no"] == [80, 100]
    assert d["remark"] == ["big wall", ""] and d["text"] == ["big wall", "big wall"]
    assert d["word_timestamp"][0] == [["big", 2.2, 2.6], ["wall", 2.7, 3.0]]
    sk = d["skeletons"][0]
    assert sk.shape == (20, 25, 3) and sk.dtype == np.float32
    # frame 0 of the gesture is frame 10 of the stream; Kinect flips x and z of our axes
    np.testing.assert_allclose(sk[0, 0], pos[10, 0] * np.array([-1, 1, -1]), atol=1e-6)
    assert release_dict([seg], g, {"v_0": None}.get)["skeletons"][0].shape == (0, 25, 3)


def test_written_pickle_reads_back_as_the_same_gestures_words_and_motion(tmp_path):
    from tgt_dataset.ingest.common import IngestParams, Job
    from tgt_dataset.ingest.ted_gesture_type import load_clips, write_release

    rng = np.random.default_rng(3)
    words = (WordTiming("a", 10.0, 10.4), WordTiming("round", 10.5, 11.0), WordTiming("ball", 11.1, 11.8))
    seg = Segment("talk_2", "talk", "s", 10.0, 12.0, words)
    pos = rng.normal(size=(60, 13, 3)).astype(np.float32)  # 30 fps: resampled to 25 on the way out
    pos[:, 0] = 0.0  # root-relative, as a corpus's 3D stream is
    seq = PoseSequence(pos, 30.0, "canonical", "root_rel_m", start=10.0)
    gestures = [GestureAnnotation("talk_2", 10.0, 10.8, "Beat", id="b"),
                GestureAnnotation("talk_2", 10.8, 12.0, "Imagistic", words=("round", "ball"), id="i")]
    path = write_release(tmp_path / "ted_gesture_type.pickle", release_dict([seg], gestures, {"talk_2": seq}.get))
    again = write_release(tmp_path / "again.pickle", release_dict([seg], gestures, {"talk_2": seq}.get))
    assert path.read_bytes() == again.read_bytes()  # the bytes depend on the values only
    (clip,) = load_clips(Job("ted_gesture_type", "x", (("file", str(path)),)), IngestParams(source="ted_gesture_type"))
    assert clip.segment.id == "talk_2" and clip.segment.video == "talk"
    assert [(w.text, w.start, w.end) for w in clip.segment.words] == [(w.text, w.start, w.end) for w in words]
    assert [(g.type, g.start, g.end, g.words) for g in clip.gestures] == \
        [("Beat", 10.0, 10.8, ()), ("Imagistic", 10.8, 12.0, ("round", "ball"))]
    back = clip.streams["3d"].positions  # canonical again, at 25 fps
    want = resample_rate(pos, 30.0, 25.0)[:len(back)]
    assert len(back) == 50
    kept = [j for j in range(13) if j != 4]  # Kinect-25 has no nose: it comes back missing
    np.testing.assert_allclose(back[:, kept], want[:, kept], atol=1e-5)
    assert np.isnan(back[:, 4]).all()
