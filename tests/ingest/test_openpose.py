import json

import numpy as np
import pytest

from tgt_dataset.errors import InputError
from tgt_dataset.ingest.openpose import read_openpose_folder, track_speaker
from tgt_dataset.skeletons import get_skeleton

from .conftest import body25_person, write_frames

B25 = get_skeleton("openpose_body25")


def test_zeros_become_missing_never_positions(tmp_path):
    rng = np.random.default_rng(0)
    p = body25_person(rng, missing=("LWrist", "RKnee"))
    v = read_openpose_folder(write_frames(tmp_path / "v", [[p], [p]]))
    assert v.skeleton == "openpose_body25" and v.body.shape == (2, 25, 2)
    assert np.isnan(v.body[:, B25.index("LWrist")]).all() and (v.body_conf[:, B25.index("LWrist")] == 0).all()
    np.testing.assert_allclose(v.body[0, B25.index("Neck")], p[B25.index("Neck"), :2], rtol=1e-6)
    assert not (v.body == 0).any()


def test_main_speaker_is_tracked_among_several_people(tmp_path):
    rng = np.random.default_rng(1)
    frames = []
    for t in range(30):
        speaker = body25_person(rng, center=(600 + 3 * t, 360), conf=0.8)
        audience = body25_person(rng, center=(200, 650), scale=0.4, conf=0.5)
        walker = body25_person(rng, center=(1100 - 20 * t, 380), conf=0.9 if t > 0 else 0.3)
        people = [audience, walker, speaker] if t % 2 else [speaker, audience, walker]
        frames.append(people if t != 10 else [audience])  # frame 10: the speaker was not detected
    v = read_openpose_folder(write_frames(tmp_path / "v", frames))
    neck = v.body[:, B25.index("Neck"), 0]
    expected = 600 + 3 * np.arange(30)
    ok = np.arange(30) != 10
    np.testing.assert_allclose(neck[ok], expected[ok], atol=3)
    assert np.isnan(neck[10])  # the audience member is too far to be the speaker
    assert v.n_people.tolist()[:3] == [3, 3, 3] and v.n_people[10] == 1


def test_track_speaker_reacquires_after_long_absence():
    def person(x):
        p = np.full((25, 3), np.nan)
        p[:, 0], p[:, 1], p[:, 2] = x, 300.0, 0.9
        p[B25.index("RShoulder"), 0] = x - 80
        p[B25.index("LShoulder"), 0] = x + 80
        return p

    upper = [B25.index(n) for n in ("Nose", "Neck", "RShoulder", "RElbow", "RWrist", "LShoulder", "LElbow", "LWrist")]
    bodies = [[person(500)]] * 3 + [[]] * 5 + [[person(1200)]] * 3
    assert track_speaker(bodies, upper, reacquire=25) == [0, 0, 0] + [None] * 5 + [None] * 3
    assert track_speaker(bodies, upper, reacquire=4) == [0, 0, 0] + [None] * 5 + [0, 0, 0]


def test_coco18_face_and_hands(tmp_path):
    p = np.tile([100.0, 200.0, 0.9], (18, 1))
    v = read_openpose_folder(write_frames(tmp_path / "v", [[p]] * 3, face=True, hands=True))
    assert v.skeleton == "openpose_coco18" and v.body.shape == (3, 18, 2)
    assert v.face.shape == (3, 70, 2) and v.hands.shape == (3, 42, 2)
    assert not np.isnan(v.hands[:, :21]).any() and np.isnan(v.hands[:, 21:]).all()  # right hand all zeros


def test_missing_frame_files_become_nan_rows(tmp_path):
    rng = np.random.default_rng(2)
    folder = write_frames(tmp_path / "v", [[body25_person(rng)]] * 4)
    (folder / "vid_000000000002_keypoints.json").unlink()
    v = read_openpose_folder(folder)
    assert v.n_frames == 4 and v.present.tolist() == [True, True, False, True]
    assert np.isnan(v.body[2]).all()


@pytest.mark.parametrize("content, what", [
    ("{not json", "not valid JSON"),
    (json.dumps({"people": [{"pose_keypoints_2d": [1.0] * 74}]}), "has 74 values"),
    (json.dumps({"people": [{"pose_keypoints_2d": [1.0] * 30}]}), "has 30 values, expected 75"),
    (json.dumps({"persons": []}), '"people" list'),
])
def test_malformed_frame_names_file_and_frame(tmp_path, content, what):
    rng = np.random.default_rng(3)
    folder = write_frames(tmp_path / "v", [[body25_person(rng)]] * 3)
    bad = folder / "vid_000000000001_keypoints.json"
    bad.write_text(content)
    with pytest.raises(InputError) as e:
        read_openpose_folder(folder)
    assert str(bad) in str(e.value) and "frame 1" in str(e.value) and what in str(e.value)


def test_real_signer_body25_face_hands(real):
    v = read_openpose_folder(real / "openpose" / "signer_body25_face_hands")
    assert v.n_frames == 9 and v.skeleton == "openpose_body25"
    assert v.body.shape == (9, 25, 2) and v.face.shape == (9, 70, 2) and v.hands.shape == (9, 42, 2)
    assert v.n_people.tolist() == [1] * 9
    raw = json.loads((real / "openpose" / "signer_body25_face_hands" / "video_000000000000_keypoints.json").read_text())
    kp = np.array(raw["people"][0]["pose_keypoints_2d"]).reshape(25, 3)
    seen = kp[:, 2] > 0
    np.testing.assert_allclose(v.body[0][seen], kp[seen, :2], rtol=1e-6)
    assert np.isnan(v.body[0][~seen]).all()
    face = np.array(raw["people"][0]["face_keypoints_2d"]).reshape(70, 3)
    np.testing.assert_allclose(v.face[0][face[:, 2] > 0], face[face[:, 2] > 0, :2], rtol=1e-6)


def test_real_upper_body_crop_has_no_legs(real):
    v = read_openpose_folder(real / "openpose" / "upper_body_93_frames")
    assert v.n_frames == 93 and v.frame_numbers[0] == 0 and v.frame_numbers[-1] == 92
    legs = [B25.index(n) for n in ("RKnee", "LKnee", "RAnkle", "LAnkle")]
    assert np.isnan(v.body[:, legs]).all()  # out of frame: 0, 0, 0 in every file
    assert not np.isnan(v.body[:, B25.index("Neck")]).any()


def test_ids_keep_unicode_letters():
    from tgt_dataset.ingest.words import safe_id

    assert safe_id("講演") == "講演"
    assert safe_id("Café talk 2") == "Café_talk_2"
    assert safe_id("हिन्दी_वार्ता") == "हिन्दी_वार्ता"  # combining vowel signs are part of the word
    assert safe_id("Cafe\u0301") == safe_id("Café") == "Café"  # NFD (macOS file names) and NFC agree
    assert safe_id("a/b\\c:d\x00e\u200bf\n") == "a_b_c_d_e_f"  # no separators, controls or invisible marks
    assert safe_id("talk_01.json") == "talk_01.json" and safe_id("///") == "x"
    long = safe_id("講" * 200)
    assert len(long.encode()) <= 200 and long != safe_id("講" * 199 + "演")  # bounded, still distinct


def test_unicode_video_folder_keeps_its_name(tmp_path):
    from tgt_dataset.corpus import read_corpus
    from tgt_dataset.ingest.common import IngestParams
    from tgt_dataset.ingest.stage import ingest

    rng = np.random.default_rng(5)
    root = tmp_path / "openpose"
    write_frames(root / "講演", [[body25_person(rng)]] * 3)
    write_frames(root / "トーク", [[body25_person(rng)]] * 3)
    out = tmp_path / "corpus"
    ingest("openpose", root, out, IngestParams("openpose"), workers=1)
    c = read_corpus(out)
    assert sorted(c.segments_df["video"]) == sorted(["講演", "トーク"])
    assert sorted(p.name for p in (out / "poses").iterdir()) == sorted(["講演.npz", "トーク.npz"])
