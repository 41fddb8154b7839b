"""OpenPose joint layouts (BODY_25, BODY_25B, COCO-18) and normalised coordinates (--keypoint_scale 3/4)."""

import json

import numpy as np
import pandas as pd
import pytest

from tgt_dataset.corpus import read_corpus
from tgt_dataset.errors import InputError, TgtError
from tgt_dataset.ingest.common import IngestParams
from tgt_dataset.ingest.openpose import detect_layout, read_openpose_folder
from tgt_dataset.ingest.openpose_source import list_jobs
from tgt_dataset.ingest.stage import ingest
from tgt_dataset.skeletons import get_skeleton
from tgt_dataset.validate import validate_artifact

from .conftest import body25_person, write_frames

B25 = get_skeleton("openpose_body25")
# OpenPose's BODY_25B order (poseParameters.cpp): COCO-17, then UpperNeck, HeadTop and the six foot points.
B25B = ("Nose", "LEye", "REye", "LEar", "REar", "LShoulder", "RShoulder", "LElbow", "RElbow", "LWrist", "RWrist",
        "LHip", "RHip", "LKnee", "RKnee", "LAnkle", "RAnkle", "UpperNeck", "HeadTop", "LBigToe", "LSmallToe",
        "LHeel", "RBigToe", "RSmallToe", "RHeel")
COCO18 = get_skeleton("openpose_coco18")


def body25b_person(rng, **kw):
    """The same plausible person as body25_person, written in BODY_25B order (UpperNeck between the neck and
    the nose, HeadTop above the eyes)."""
    p = body25_person(rng, **kw)
    b = {n: p[B25.index(n)] for n in B25.joint_names}
    out = np.zeros((25, 3))
    for i, n in enumerate(B25B):
        if n in ("UpperNeck", "HeadTop"):
            if b["Neck"][2] > 0 and b["Nose"][2] > 0:
                out[i] = 0.5 * (b["Neck"] + b["Nose"]) if n == "UpperNeck" else b["Nose"] + [0.0, -60.0, 0.0]
        else:
            out[i] = b[n]
    return out


def coco17_like_person(rng):
    """18 points in MS-COCO order (eyes at 1-2, shoulders at 5-6) plus one extra point: not COCO-18."""
    b = body25b_person(rng)
    return np.concatenate([b[:17], b[17:18]])


def _frames(make, n=12, seed=0, **kw):
    rng = np.random.default_rng(seed)
    return [[make(rng, center=(600.0 + 2 * t, 380.0), **kw)] for t in range(n)]


def test_body25b_is_detected_and_mapped_not_read_as_body25(tmp_path):
    """The issue's case: BODY_25B read as BODY_25 put an eye in the neck and the right shoulder slots."""
    frames = _frames(body25b_person)
    folder = write_frames(tmp_path / "talk", frames)
    out = tmp_path / "corpus"
    ingest("openpose", folder, out, IngestParams("openpose"), workers=1)
    assert validate_artifact(out) == []
    c = read_corpus(out)
    (sid,) = c.segment_ids
    p = c.pose(sid, "2d")
    assert p.skeleton == "openpose_body25" and p.positions.shape == (12, 25, 2)
    raw = np.array([f[0] for f in frames])  # (T, 25, 3) BODY_25B
    for name in ("Nose", "RShoulder", "LShoulder", "RElbow", "LWrist", "RHip", "LEye", "REar", "RHeel"):
        np.testing.assert_allclose(p.positions[:, B25.index(name)], raw[:, B25B.index(name), :2], rtol=1e-5)
    # neck and mid-hip do not exist in BODY_25B: derived (mean of the shoulders / hips) and marked so
    neck = 0.5 * (raw[:, B25B.index("LShoulder"), :2] + raw[:, B25B.index("RShoulder"), :2])
    np.testing.assert_allclose(p.positions[:, B25.index("Neck")], neck, rtol=1e-5)
    assert p.filled is not None
    assert p.filled[:, B25.index("Neck")].all() and p.filled[:, B25.index("MidHip")].all()
    assert p.filled.sum() == 2 * 12
    # nothing lost: the points BODY_25 has no slot for (UpperNeck, HeadTop) stay in the native stream
    nat = c.pose(sid, "2d_native")
    assert nat.skeleton == "openpose_body25b" and nat.positions.shape == (12, 25, 2)
    np.testing.assert_allclose(nat.positions, raw[:, :, :2], rtol=1e-5)
    # the QC no longer sees a speaker facing back (it did: the "shoulders" were the eyes)
    report = (out / "report.md").read_text()
    assert "facing back" not in report
    assert "BODY_25B" in report  # the layout decided is in the report
    stats = json.loads(pd.read_parquet(out / "report.parquet")["stats"].iloc[0])
    assert stats["keypoints"] == "body25b" and stats["coordinates"] == "pixels"


def test_body25_is_detected_on_body25_data(tmp_path):
    v = read_openpose_folder(write_frames(tmp_path / "v", _frames(body25_person)))
    assert v.layout == "body25" and v.skeleton == "openpose_body25" and v.native is None
    assert v.derived is None or not v.derived.any()
    lay, ev = detect_layout([np.array([f[0] for f in _frames(body25_person)])], 25)
    assert lay == "body25" and "12 of 12" in ev


def test_explicit_layout_is_used_and_checked_against_the_count(tmp_path):
    folder = write_frames(tmp_path / "v", _frames(body25b_person, n=4))
    v = read_openpose_folder(folder, keypoints="body25b")
    assert v.layout == "body25b"
    with pytest.raises(InputError, match="keypoints=coco18 expects 18 points") as e:
        read_openpose_folder(folder, keypoints="coco18")
    assert str(folder) in str(e.value)
    with pytest.raises(TgtError, match="keypoints="):
        read_openpose_folder(folder, keypoints="body_25")
    # told body25 on BODY_25B data: done as told, but the disagreement is noted
    v = read_openpose_folder(folder, keypoints="body25")
    assert v.layout == "body25" and any("BODY_25B" in n for n in v.notes)


def test_ambiguous_or_missing_evidence_stops_with_one_line(tmp_path):
    mixed = _frames(body25_person, n=6) + _frames(body25b_person, n=6, seed=1)
    folder = write_frames(tmp_path / "mixed", mixed)
    with pytest.raises(InputError) as e:
        read_openpose_folder(folder)
    msg = str(e.value)
    assert str(folder) in msg and "keypoints=body25" in msg and "\n" not in msg
    # no frame shows the points that tell the layouts apart: refuse to guess
    blind = _frames(body25_person, n=5, missing=("Nose",))
    folder = write_frames(tmp_path / "blind", blind)
    with pytest.raises(InputError, match="cannot tell BODY_25 from BODY_25B"):
        read_openpose_folder(folder)
    assert read_openpose_folder(folder, keypoints="body25").layout == "body25"


def test_18_points_must_look_like_coco18(tmp_path):
    rng = np.random.default_rng(4)
    folder = write_frames(tmp_path / "c17", [[coco17_like_person(rng)] for _ in range(6)])
    with pytest.raises(InputError, match="contradicts") as e:
        read_openpose_folder(folder)
    assert str(folder) in str(e.value)
    # a real COCO-18 person (BODY_25 without MidHip and feet) is read as coco18
    names = COCO18.joint_names
    good = []
    for t in range(6):
        p = body25_person(rng)
        good.append([np.array([p[B25.index(n)] for n in names])])
    v = read_openpose_folder(write_frames(tmp_path / "c18", good))
    assert v.layout == "coco18" and v.skeleton == "openpose_coco18"
    with pytest.raises(InputError, match="keypoints=body25b expects 25 points"):
        read_openpose_folder(tmp_path / "c18", keypoints="body25b")


def test_real_samples_are_body25(real):
    for name in ("signer_body25_face_hands", "upper_body_93_frames"):
        v = read_openpose_folder(real / "openpose" / name)
        assert v.layout == "body25", name


def _normalised(frames, w=1280.0, h=720.0, signed=False):
    out = []
    for people in frames:
        row = []
        for p in people:
            q = p.copy()
            seen = q[:, 2] > 0
            if signed:
                q[seen, 0] = q[seen, 0] / (w - 1) * 2 - 1
                q[seen, 1] = q[seen, 1] / (h - 1) * 2 - 1
            else:
                q[seen, 0] /= (w - 1)
                q[seen, 1] /= (h - 1)
            row.append(q)
        out.append(row)
    return out


@pytest.mark.parametrize("signed", [False, True])
def test_normalised_coordinates_are_stored_as_such(tmp_path, signed):
    px = _frames(body25_person, n=80, scale=0.7)  # the whole body inside the 1280 x 720 frame
    for t, people in enumerate(px):  # a moving speaker: not a still picture
        people[0][:, 0] += 30 * np.sin(t / 5)
    folder = write_frames(tmp_path / "talk", _normalised(px, signed=signed))
    out = tmp_path / "corpus"
    params = IngestParams("openpose", coordinates="signed" if signed else "auto")
    ingest("openpose", folder, out, params, workers=1)
    assert validate_artifact(out) == []
    c = read_corpus(out)
    p = c.pose(c.segment_ids[0], "2d")
    assert p.space == "image_norm"
    raw = np.array([f[0] for f in px])
    np.testing.assert_allclose(p.positions[..., 0], raw[..., 0] / 1279, atol=1e-5)
    np.testing.assert_allclose(p.positions[..., 1], raw[..., 1] / 719, atol=1e-5)
    report = (out / "report.md").read_text()
    assert "too small" not in report and "still picture" not in report
    assert "normalised" in report


def test_normalised_coordinates_become_pixels_when_the_frame_size_is_known(tmp_path):
    px = _frames(body25_person, n=80, scale=0.7)
    for t, people in enumerate(px):
        people[0][:, 0] += 30 * np.sin(t / 5)
    folder = write_frames(tmp_path / "talk", _normalised(px))
    out = tmp_path / "corpus"
    ingest("openpose", folder, out, IngestParams("openpose", image_width=1280, image_height=720), workers=1)
    c = read_corpus(out)
    p = c.pose(c.segment_ids[0], "2d")
    assert p.space == "image_px"
    raw = np.array([f[0] for f in px])
    np.testing.assert_allclose(p.positions, raw[..., :2], atol=1e-3)
    report = (out / "report.md").read_text()
    assert "too small" not in report and "still picture" not in report


def test_pixel_coordinates_are_not_taken_for_normalised(tmp_path):
    v = read_openpose_folder(write_frames(tmp_path / "v", _frames(body25_person, n=3)))
    assert v.coordinates == "pixels"
    with pytest.raises(InputError, match="coordinates=unit"):
        read_openpose_folder(tmp_path / "v", coordinates="unit")


def test_video_folders_named_like_json_files(tmp_path):
    """A folder of per-video folders whose names end in .json was refused (IsADirectoryError)."""
    root = tmp_path / "openpose"
    write_frames(root / "talk_01.json", _frames(body25_person, n=3))
    write_frames(root / "talk_02.json", _frames(body25_person, n=4, seed=1))
    jobs = list_jobs(root, IngestParams("openpose"))
    assert [j.video for j in jobs] == ["talk_01.json", "talk_02.json"]
    out = tmp_path / "corpus"
    s = ingest("openpose", root, out, IngestParams("openpose"), workers=1)
    assert s.segments == 2 and s.frames == 7
    # a one-video folder holding a stray folder named *.json: the folder is not a frame file
    one = write_frames(tmp_path / "one", _frames(body25_person, n=3))
    (one / "vid_000000000099_keypoints.json").mkdir()
    assert read_openpose_folder(one).n_frames == 3


def _rewrite_as_body25b(src, dst):
    """Real BODY_25 frames rewritten in BODY_25B order (UpperNeck between the neck and the nose, no HeadTop)."""
    dst.mkdir(parents=True)
    for f in sorted(src.glob("*.json")):
        d = json.loads(f.read_text())
        for person in d["people"]:
            kp = np.array(person["pose_keypoints_2d"]).reshape(25, 3)
            out = np.zeros((25, 3))
            for i, n in enumerate(B25B):
                if n in B25.joint_names:
                    out[i] = kp[B25.index(n)]
            neck, nose = kp[B25.index("Neck")], kp[B25.index("Nose")]
            if neck[2] > 0 and nose[2] > 0:
                out[B25B.index("UpperNeck")] = 0.5 * (neck + nose)
            person["pose_keypoints_2d"] = out.ravel().tolist()
        (dst / f.name).write_text(json.dumps(d))
    return dst


@pytest.mark.parametrize("name", ["signer_body25_face_hands", "upper_body_93_frames"])
def test_real_poses_written_as_body25b_are_detected_and_mapped_back(real, tmp_path, name):
    src = real / "openpose" / name
    orig = read_openpose_folder(src)
    v = read_openpose_folder(_rewrite_as_body25b(src, tmp_path / name))
    assert v.layout == "body25b" and v.skeleton == "openpose_body25"
    same = [i for i, n in enumerate(B25.joint_names) if n not in ("Neck", "MidHip")]
    np.testing.assert_allclose(v.body[:, same], orig.body[:, same], rtol=1e-6)
    # the derived neck (mean of the shoulders) lies close to OpenPose's own neck: within a tenth of the shoulders
    sh = np.linalg.norm(orig.body[:, B25.index("RShoulder")] - orig.body[:, B25.index("LShoulder")], axis=-1)
    err = np.linalg.norm(v.body[:, B25.index("Neck")] - orig.body[:, B25.index("Neck")], axis=-1)
    ok = np.isfinite(err)
    assert ok.any() and (err[ok] < 0.1 * sh[ok]).all()
    assert v.derived[ok, B25.index("Neck")].all()


def test_frames_mixing_normalised_and_pixel_coordinates_are_refused(tmp_path):
    px = _frames(body25_person, n=4, scale=0.7)
    frames = px[:2] + _normalised(px[2:])
    folder = write_frames(tmp_path / "v", frames)
    with pytest.raises(InputError, match="within -1..1") as e:
        read_openpose_folder(folder)
    assert "vid_000000000002_keypoints.json" in str(e.value) and "frame 2" in str(e.value)


def test_normalised_clip_is_cleaned_in_frame_units(tmp_path):
    from tgt_dataset.ingest.clean import CleanParams

    px = _frames(body25_person, n=40, scale=0.7)
    px[20][0][B25.index("RWrist"), :2] += (300.0, 0.0)  # a glitch of 300 px, a quarter of the frame
    folder = write_frames(tmp_path / "talk", _normalised(px))
    out = tmp_path / "corpus"
    ingest("openpose", folder, out, IngestParams("openpose", clean=CleanParams(outlier_min_px=2.0)),
           workers=1)
    p = read_corpus(out).pose("talk", "2d")
    assert p.space == "image_norm"
    w = p.positions[:, B25.index("RWrist"), 0]
    assert abs(w[20] - w[19]) < 0.01  # replaced: the 2 px floor is 2/720 of the frame, not 2 frame widths
