"""The fast OpenPose reader gives the same video as the reference reader, value for value (and hands
anything unexpected to the reference, whose errors name the problem)."""

import dataclasses
import json

import numpy as np
import pytest

from tests.ingest.conftest import body25_person
from tgt_dataset.errors import InputError
from tgt_dataset.ingest.openpose import read_openpose_folder, read_openpose_folder_reference
from tgt_dataset.ingest.openpose_fast import read_fast
from tgt_dataset.provenance import sha256_file


def assert_same(fast, ref):
    for f in dataclasses.fields(ref):
        if f.name == "file_sha256":
            continue
        x, y = getattr(fast, f.name), getattr(ref, f.name)
        if isinstance(y, np.ndarray) or isinstance(x, np.ndarray):
            assert x is not None and y is not None, f.name
            assert (x.dtype, x.shape) == (y.dtype, y.shape), f.name
            assert np.array_equal(x, y, equal_nan=True), f.name
        else:
            assert x == y, f.name


def _messy_video(folder, rng, frames=240, normalised=False, body_points=25):
    """People coming and going, missing joints, missing files, faces and hands on some people only."""
    folder.mkdir()
    for t in range(frames):
        if t and rng.random() < 0.05:
            continue
        people = []
        for k in range(int(rng.integers(0, 4))):
            p = body25_person(rng, center=(500 + 250 * k + 40 * np.sin(t / 9), 360), scale=rng.uniform(0.6, 1.4))
            p[rng.random(25) < 0.15] = 0.0
            if body_points == 18:
                p = p[:18]
            if normalised:
                p = np.column_stack([p[:, 0] / 2000, p[:, 1] / 1000, p[:, 2]])  # within 0..1
            q = {"person_id": [-1], "pose_keypoints_2d": p.ravel().round(5).tolist()}
            if rng.random() < 0.5:
                q["face_keypoints_2d"] = rng.uniform(0, 1 if normalised else 700, 210).round(4).tolist()
            if rng.random() < 0.5:
                q["hand_left_keypoints_2d"] = rng.uniform(0, 1 if normalised else 700, 63).round(4).tolist()
            q["hand_right_keypoints_2d"] = []
            people.append(q)
        (folder / f"x_{t:012d}_keypoints.json").write_text(json.dumps({"version": 1.3, "people": people}))
    return folder


@pytest.mark.parametrize("seed", [0, 1, 2])
@pytest.mark.parametrize("opts", [{}, {"max_jump": 0.4, "reacquire": 3}, {"reacquire": 0}])
def test_fast_reader_equals_reference(tmp_path, seed, opts):
    folder = _messy_video(tmp_path / "v", np.random.default_rng(seed))
    fast = read_fast(folder, **opts)
    assert fast is not None
    assert_same(fast, read_openpose_folder_reference(folder, **opts))
    # it hashed every frame it read, as provenance would
    for name, digest in fast.file_sha256.items():
        assert sha256_file(folder / name) == digest
    assert len(fast.file_sha256) == len(list(folder.glob("*.json")))


@pytest.mark.parametrize("kw", [{"normalised": True}, {"body_points": 18}])
def test_fast_reader_equals_reference_other_layouts(tmp_path, kw):
    folder = _messy_video(tmp_path / "v", np.random.default_rng(5), **kw)
    fast = read_fast(folder)
    assert fast is not None
    ref = read_openpose_folder_reference(folder)
    assert_same(fast, ref)
    assert ref.space == ("image_norm" if kw.get("normalised") else "image_px")


def test_fast_reader_equals_reference_on_real_samples(real):
    for folder in sorted(p for p in (real / "openpose").iterdir() if p.is_dir()):
        fast = read_fast(folder)
        assert fast is not None, folder
        assert_same(fast, read_openpose_folder_reference(folder))


@pytest.mark.parametrize("bad", ['{"people": [{"pose_keypoints_2d": [1, 2]}]}', "not json", "",
                                 '{"people": [{"pose_keypoints_2d": [NaN]}]}', '[1, 2]'])
def test_unexpected_files_get_the_reference_error(tmp_path, bad):
    folder = _messy_video(tmp_path / "v", np.random.default_rng(0), frames=20)
    (folder / "x_000000000003_keypoints.json").write_text(bad)
    assert read_fast(folder) is None
    with pytest.raises(InputError) as fast_err:
        read_openpose_folder(folder)
    with pytest.raises(InputError) as ref_err:
        read_openpose_folder_reference(folder)
    assert str(fast_err.value) == str(ref_err.value)
    assert "x_000000000003_keypoints.json" in str(fast_err.value)


def test_input_hash_from_the_readers_hashes_is_provenances_digest(tmp_path):
    """The stage builds the input folder's sha256 from the frames' hashes the reader made while reading them
    (each file read once); files no reader read (notes, hidden files, nested folders, links) it hashes itself."""
    from tgt_dataset.ingest.common import IngestParams
    from tgt_dataset.ingest.stage import ingest
    from tgt_dataset.provenance import sha256_input

    root = tmp_path / "op"
    root.mkdir()
    _messy_video(root / "talk", np.random.default_rng(1), frames=30)
    (root / "README.txt").write_text("notes")
    (root / ".hidden").write_text("x")
    (root / "extra" / "deeper").mkdir(parents=True)
    (root / "extra" / "deeper" / "notes.txt").write_text("deep")
    (root / "talk" / "notes.txt").write_text("not a frame")
    (root / "link.txt").symlink_to(root / "README.txt")
    (root / "linked_folder").symlink_to(root / "extra")
    out = tmp_path / "corpus"
    ingest("openpose", root, out, IngestParams("openpose"), workers=1)
    stage = json.loads((out / "_stage.json").read_text())
    assert stage["inputs"]["input"]["sha256"] == sha256_input(root)
