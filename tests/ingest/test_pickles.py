"""Yoon's TED pickles and the TED Gesture-Type release, built here as plain-data pickles."""

import os
import pickle

import numpy as np
import pytest

from tgt_dataset.errors import InputError
from tgt_dataset.ingest import ted_gesture_type, yoon
from tgt_dataset.ingest.common import IngestParams
from tgt_dataset.skeletons import CANONICAL, get_skeleton


def _yoon_clip(rng, f0, n, words):
    sk = np.zeros((n, 24), np.float32)
    for t in range(n):
        pts = np.array([[640, 200], [640, 260], [560, 265], [530, 350], [540, 430], [720, 265], [750, 350],
                        [740, 430]], float) + rng.normal(0, 1, (8, 2))
        sk[t] = np.concatenate([pts, np.full((8, 1), 0.8)], axis=1).ravel()
    sk[3] = 0  # nobody found in this frame
    return {"vid": "vidA", "start_frame_no": f0, "end_frame_no": f0 + n, "words": words, "skeletons": sk}


def test_yoon_pickle(tmp_path):
    rng = np.random.default_rng(0)
    data = [{"vid": "vidA", "clips": [_yoon_clip(rng, 100, 80, [["hello", 102, 110.5], ["world", 111, 130]]),
                                      _yoon_clip(rng, 300, 90, [])]}]
    f = tmp_path / "ted_gesture_dataset_val.pickle"
    f.write_bytes(pickle.dumps(data))
    (job,) = yoon.list_jobs(f, IngestParams("yoon"))
    clips = yoon.load_clips(job, IngestParams("yoon"))
    assert [c.segment.id for c in clips] == ["vidA_000", "vidA_001"] and clips[0].segment.split == "val"
    s = clips[0].segment
    assert s.start == 4.0 and s.end == pytest.approx(180 / 25)
    assert [(w.text, w.start, w.end) for w in s.words] == [("hello", 102 / 25, 110.5 / 25), ("world", 111 / 25, 130 / 25)]
    two = clips[0].streams["2d"]
    assert two.skeleton == "yoon_8" and two.positions.shape == (80, 8, 2) and two.fps == 25 and two.start == 4.0
    assert np.isnan(two.positions[3]).all() and (two.confidence[3] == 0).all()
    assert clips[0].detector_2d


def test_yoon_bad_clip_names_the_record(tmp_path):
    rng = np.random.default_rng(1)
    clip = _yoon_clip(rng, 0, 10, [])
    clip["skeletons"] = np.zeros((10, 23), np.float32)
    f = tmp_path / "ted_gesture_dataset_train.pickle"
    f.write_bytes(pickle.dumps([{"vid": "v", "clips": [clip]}]))
    with pytest.raises(InputError, match=r"train.pickle: record video v clip 0 frame 0: expected 24 numbers"):
        yoon.load_clips(yoon.list_jobs(f, IngestParams("yoon"))[0], IngestParams("yoon"))


class _Evil:
    def __reduce__(self):
        return (os.system, ("echo owned",))


def test_yoon_crafted_pickle_is_refused(tmp_path):
    f = tmp_path / "ted_gesture_dataset_test.pickle"
    f.write_bytes(pickle.dumps([{"vid": "v", "clips": [_Evil()]}]))
    with pytest.raises(InputError, match="unsafe pickle"):
        yoon.load_clips(yoon.list_jobs(f, IngestParams("yoon"))[0], IngestParams("yoon"))


def _kinect_pose(n, x=0.0):
    k = get_skeleton("kinect_v2")
    p = np.zeros((n, 25, 3), np.float32)
    for j, name in enumerate(k.joint_names):
        p[:, j] = (0.0, 0.1 * j, 2.5)
    p[:, k.index("shoulderL"), 0] = -0.2 + x  # Kinect axes: the speaker's left at -x
    p[:, k.index("shoulderR"), 0] = 0.2 + x
    p[:, k.index("head"), 1] = 0.6
    p[:, k.index("spineBase"), 1] = -0.2
    return p


def test_ted_gesture_type_release(tmp_path):
    d = {"vid_id": ["vidB"] * 3, "gesture_id": ["vidB_0_0", "vidB_0_1", "vidB_1_0"],
         "gesture_type": ["Beat", "Imagistic", "No-Gesture"], "start_frame_no": [50, 75, 200],
         "end_frame_no": [75, 110, 230], "text": ["so this", "big thing", "well"],
         "remark": ["", "big", ""],
         "word_timestamp": [[["so", 2.0, 2.4], ["this", 2.5, 2.9]], [["big", 3.1, 3.5], ["thing", 3.6, 4.2]],
                            [["well", 8.1, 8.6]]],
         "skeletons": [_kinect_pose(25), _kinect_pose(35), _kinect_pose(30)]}
    f = tmp_path / "ted_gesture_type.pickle"
    f.write_bytes(pickle.dumps(d))
    clips = ted_gesture_type.load_clips(ted_gesture_type.list_jobs(f, IngestParams("ted_gesture_type"))[0],
                                        IngestParams("ted_gesture_type"))
    by_id = {c.segment.id: c for c in clips}
    c0 = by_id["vidB_0"]
    assert c0.segment.start == 2.0 and c0.segment.end == pytest.approx(110 / 25)
    assert [w.text for w in c0.segment.words] == ["so", "this", "big", "thing"]
    g = {x.id: x for x in c0.gestures}
    assert g["vidB_0_1"].type == "Imagistic" and g["vidB_0_1"].words == ("big",)
    assert g["vidB_0_1"].start == 3.0 and g["vidB_0_1"].end == 4.4 and g["vidB_0_0"].words == ()
    assert all(x.source == "ted_gesture_type" for x in c0.gestures)
    nat = c0.streams["3d_native"]
    assert nat.skeleton == "kinect_v2" and nat.positions.shape == (60, 25, 3) and nat.fps == 25
    canon = c0.streams["3d"].positions
    assert canon[0, CANONICAL.index("l_shoulder"), 0] > 0  # Kinect axes flipped: left at +x
    assert by_id["vidB_1"].segment.start == 8.0


def test_ted_gesture_type_parallel_lists_must_match(tmp_path):
    d = {k: [] for k in ted_gesture_type.KEYS}
    d["gesture_id"] = ["a_0_0"]
    f = tmp_path / "bad.pickle"
    f.write_bytes(pickle.dumps(d))
    with pytest.raises(InputError, match="list 'vid_id' has 0 entries but gesture_id has 1"):
        ted_gesture_type.read_release(f)
    del d["remark"]
    f.write_bytes(pickle.dumps(d))
    with pytest.raises(InputError, match="missing key"):
        ted_gesture_type.read_release(f)
