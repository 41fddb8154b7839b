"""`tgt synth` output at talks=2: determinism, layout, formats and cross-format consistency."""

import csv
import hashlib
import io
import json
import pickle
import re
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import soundfile as sf

from tgt_dataset.artifacts import load_npz, read_stage
from tgt_dataset.corpus import read_corpus
from tgt_dataset.errors import ArtifactExistsError
from tgt_dataset.records import GESTURE_TYPES
from tgt_dataset.skeletons import CANONICAL, CANONICAL_BONES, get_skeleton
from tgt_dataset.synth import make_synth_corpus
from tgt_dataset.synth.camera import Camera, project
from tgt_dataset.synth.crowd import HEADER, simulate_batch
from tgt_dataset.synth.config import CrowdConfig
from tgt_dataset.validate import validate_artifact

TALKS, SEED = 2, 0


def digests(root: Path) -> dict[str, str]:
    return {p.relative_to(root).as_posix(): hashlib.sha256(p.read_bytes()).hexdigest()
            for p in sorted(root.rglob("*")) if p.is_file()}


@pytest.fixture(scope="module")
def out(tmp_path_factory) -> Path:
    p = tmp_path_factory.mktemp("synth") / "a"
    make_synth_corpus(p, talks=TALKS, seed=SEED, progress=False)
    return p


@pytest.fixture(scope="module")
def talks(out) -> list[dict]:
    return json.loads((out / "truth" / "talks.json").read_text())["talks"]


def test_same_seed_same_bytes(out, tmp_path):
    again = tmp_path / "b"
    make_synth_corpus(again, talks=TALKS, seed=SEED, progress=False)
    a, b = digests(out), digests(again)
    assert a.keys() == b.keys()
    assert [k for k in a if a[k] != b[k]] == []
    assert len(a) > 1000  # every OpenPose frame is compared too


@pytest.mark.slow
def test_process_pool_gives_the_same_bytes(out, tmp_path):
    pooled = tmp_path / "pool"
    make_synth_corpus(pooled, talks=TALKS, seed=SEED, workers=2, talks_per_worker=1, progress=False)
    assert digests(pooled) == digests(out)


def test_other_seed_differs(out, tmp_path):
    other = tmp_path / "other"
    make_synth_corpus(other, talks=1, seed=SEED + 1, clips_per_talk=2, progress=False)
    a, b = digests(out), digests(other)
    shared = set(a.values()) & set(b.values())
    assert len(shared) <= 0.01 * len(b)
    vids_a = {p.name for p in (out / "openpose").iterdir()}
    vids_b = {p.name for p in (other / "openpose").iterdir()}
    assert not vids_a & vids_b
    assert (out / "mturk" / "batch_results.csv").read_bytes() != (other / "mturk" / "batch_results.csv").read_bytes()


def test_refuses_to_overwrite(out):
    with pytest.raises(ArtifactExistsError):
        make_synth_corpus(out, talks=1, seed=SEED, progress=False)


def test_layout_and_stage(out, talks):
    for d in ("openpose", "audio", "words", "mturk", "pickles", "truth", "corpus"):
        assert (out / d).is_dir(), d
    stage = read_stage(out)
    assert stage["stage"] == "synth" and stage["counts"]["talks"] == TALKS
    assert "corpus/segments.parquet" in stage["files"] and "mturk/batch_results.csv" in stage["files"]
    assert validate_artifact(out) == []
    assert validate_artifact(out / "corpus") == []
    assert len(talks) == TALKS
    for t in talks:
        v = t["video"]
        assert re.fullmatch(r"[0-9A-Za-z]{11}", v)
        assert (out / "audio" / f"{v}.wav").is_file() and (out / "words" / f"{v}.json").is_file()
        assert (out / "truth" / "pose2d_clean" / f"{v}.npz").is_file()
        assert (out / "truth" / "pose3d" / f"{v}.npz").is_file()


def test_counts_consistent_across_formats(out, talks):
    corpus = read_corpus(out)
    n_seg = len(corpus)
    n_words = len(corpus.words_df)
    n_gest = len(corpus.gestures_df)
    stage = read_stage(out)["counts"]
    assert stage["segments"] == n_seg == sum(len(t["clips"]) for t in talks)
    assert stage["words"] == n_words and stage["gestures"] == n_gest
    # word timings files
    word_files = sum(len(json.loads((out / "words" / f"{t['video']}.json").read_text())["words"]) for t in talks)
    assert word_files == n_words == len(pd.read_parquet(out / "truth" / "words.parquet"))
    # truth gestures, Gesture-Type pickle, Yoon pickles
    assert len(pd.read_parquet(out / "truth" / "gestures.parquet")) == n_gest
    gt = pickle.loads((out / "pickles" / "ted_gesture_type.pickle").read_bytes())
    assert len(gt["gesture_id"]) == n_gest
    yoon = [pickle.loads((out / "pickles" / f"ted_gesture_dataset_{s}.pickle").read_bytes())
            for s in ("train", "val", "test")]
    assert sum(len(v["clips"]) for split in yoon for v in split) == n_seg
    # frames: OpenPose files per video, WAV length, truth poses
    for t in talks:
        v, n = t["video"], t["n_frames"]
        assert len(list((out / "openpose" / v).glob("*_keypoints.json"))) == n
        info = sf.info(out / "audio" / f"{v}.wav")
        assert abs(info.frames / info.samplerate * 25 - n) <= 1
        assert load_npz(out / "truth" / "pose3d" / f"{v}.npz")["canonical"].shape == (n, 13, 3)
        assert load_npz(out / "truth" / "pose2d_clean" / f"{v}.npz")["body25"].shape == (n, 25, 2)
    # MTurk: one input row per clip plus the attention clips; every real clip has 3-5 assignments
    inp = pd.read_csv(out / "mturk" / "input.csv")
    gold = json.loads((out / "truth" / "attention_gold.json").read_text())
    assert len(inp) == n_seg + len(gold)
    assert set(inp["clip_id"]) == set(corpus.segment_ids) | set(gold)
    res = pd.read_csv(out / "mturk" / "batch_results.csv")
    assert len(res) == stage["assignments"]
    per_clip = res[~res["Input.clip_id"].str.startswith("attn_")].groupby("Input.clip_id").size()
    assert set(per_clip.index) == set(corpus.segment_ids)
    assert per_clip.between(3, 5).all()


def test_read_corpus_on_the_synth_folder(out):
    c = read_corpus(out)  # falls back to <out>/corpus
    assert c.path == out / "corpus" and len(c) > 0


def test_corpus_artifact(out):
    c = read_corpus(out)
    segs = c.segments()
    by_speaker = {}
    for s in segs:
        by_speaker.setdefault(s.speaker, set()).add(s.split)
    assert all(len(v) == 1 for v in by_speaker.values())  # split by speaker
    assert {s.split for s in segs} <= {"train", "val", "test"}
    for s in segs[:4]:
        poses = c.poses(s.id)
        p3, p2 = poses["3d"], poses["2d"]
        n = int(round(s.duration * 25))
        assert p3.skeleton == "canonical" and p3.space == "root_rel_m" and p3.positions.shape == (n, 13, 3)
        assert np.allclose(p3.positions[:, CANONICAL.index("pelvis")], 0.0)
        assert p2.skeleton == "openpose_body25" and p2.space == "image_px" and p2.positions.shape == (n, 25, 2)
        missing = p2.confidence == 0
        assert np.isnan(p2.positions[missing]).all() and not np.isnan(p2.positions[~missing]).any()
        assert abs(p3.start - s.start) < 1e-9
        for w in s.words:
            assert s.start <= w.start <= w.end <= s.end
    g = c.gestures()
    assert {x.source for x in g} == {"ground_truth"} and {x.type for x in g} <= set(GESTURE_TYPES)
    for x in g:
        if x.type == "Imagistic":
            assert x.concept and x.words
        else:
            assert not x.concept and not x.words
    # spans tile each segment
    for s in segs:
        spans = sorted((x.start, x.end) for x in c.gestures(s.id))
        assert abs(spans[0][0] - s.start) < 1e-6 and abs(spans[-1][1] - s.end) < 1e-6
        assert all(abs(a[1] - b[0]) < 1e-6 for a, b in zip(spans, spans[1:]))


def test_openpose_json_body25(out, talks):
    v = talks[0]["video"]
    files = sorted((out / "openpose" / v).glob("*_keypoints.json"))
    assert files[0].name == f"{v}_{0:012d}_keypoints.json"
    kp = []
    n_people = []
    for f in files:
        obj = json.loads(f.read_text())
        assert obj["version"] == 1.3 and isinstance(obj["people"], list)
        n_people.append(len(obj["people"]))
        for p in obj["people"]:
            assert p["person_id"] == [-1]
            k = np.array(p["pose_keypoints_2d"], dtype=float).reshape(25, 3)
            assert len(p["pose_keypoints_2d"]) == 75
            zero_c = k[:, 2] == 0
            assert (k[zero_c, :2] == 0).all()  # missing joints are 0,0,0
            assert ((k[:, 2] >= 0) & (k[:, 2] <= 1)).all()
        kp.append(obj)
    truth = load_npz(out / "truth" / "pose2d_clean" / f"{v}.npz")
    slot = truth["speaker_slot"]
    det = np.zeros((len(files), 25, 3))
    for t, obj in enumerate(kp):
        if slot[t] >= 0:
            det[t] = np.array(obj["people"][slot[t]]["pose_keypoints_2d"]).reshape(25, 3)
    b25 = get_skeleton("openpose_body25").index
    seen = (det[..., 2] > 0).mean(axis=0)
    for j in ("Nose", "Neck", "RShoulder", "LShoulder"):
        assert seen[b25(j)] > 0.95
    for j in ("RAnkle", "LAnkle", "RBigToe", "LHeel"):  # TED framing: legs out of frame
        assert seen[b25(j)] < 0.2
    assert 0.6 < seen[b25("RWrist")] < 1.0  # wrists are dropped now and then
    # noisy but close to the clean projection where seen and not swapped
    ok = (det[..., 2] > 0) & ~truth["swapped"][:, None]
    err = np.linalg.norm(det[..., :2] - truth["body25"], axis=-1)[ok]
    assert 0.5 < np.median(err) < 8.0
    assert (slot >= 0).mean() > 0.97


def test_clean_2d_is_the_projection_of_the_true_3d(out, talks):
    c = read_corpus(out)
    for t in talks:
        v = t["video"]
        p2 = load_npz(out / "truth" / "pose2d_clean" / f"{v}.npz")
        p3 = load_npz(out / "truth" / "pose3d" / f"{v}.npz")
        cam = Camera(p2["K"], p2["R"], p2["t"], 1280, 720, 0, 0, 0, 0)
        uv, z = project(p3["canonical"].astype(np.float64), cam, p3["root"].astype(np.float64))
        np.testing.assert_allclose(uv, p2["canonical"], atol=2e-2)
        uv25, _ = project(p3["body25"].astype(np.float64), cam, p3["root"].astype(np.float64))
        np.testing.assert_allclose(uv25, p2["body25"], atol=2e-2)
        assert (z > 1.0).all()
        assert np.allclose(t["camera"]["K"], p2["K"], atol=1e-5)
        # the corpus' 3D is the truth's 3D, cut per segment
        for clip in t["clips"]:
            seq = c.pose(clip["segment"], "3d")
            np.testing.assert_array_equal(seq.positions, p3["canonical"][clip["start_frame"]:clip["end_frame"]])


def test_bone_lengths_constant_in_written_3d(out, talks):
    for t in talks:
        p = load_npz(out / "truth" / "pose3d" / f"{t['video']}.npz")["canonical"].astype(np.float64)
        lengths = np.stack([np.linalg.norm(p[:, c] - p[:, q], axis=-1) for q, c in CANONICAL_BONES], 1)
        assert lengths.std(axis=0).max() < 2e-6
        spk = t["speaker"]
        assert abs(lengths[:, CANONICAL_BONES.index((5, 6))].mean() - spk["upper_arm"]) < 1e-4
        assert abs(lengths[:, CANONICAL_BONES.index((6, 7))].mean() - spk["forearm"]) < 1e-4


def test_words_json_and_word_types(out, talks):
    words = pd.read_parquet(out / "truth" / "words.parquet")
    gestures = pd.read_parquet(out / "truth" / "gestures.parquet").set_index("id")
    for t in talks:
        obj = json.loads((out / "words" / f"{t['video']}.json").read_text())
        ws = obj["words"]
        assert all(set(w) == {"word", "start", "end"} and w["start"] <= w["end"] for w in ws)
        mine = words[words["video"] == t["video"]]
        assert [w["word"] for w in ws] == list(mine["text"])
    for r in words.itertuples():
        g = gestures.loc[r.gesture]
        mid = 0.5 * (r.start + r.end)
        assert g.start - 1e-6 <= mid <= g.end + 1e-6 and r.type == g.type
        if r.representative:
            assert r.type == "Imagistic" and r.concept == g.concept


def test_beats_strike_on_audio_keyframes_of_the_wav(out, talks):
    from tgt_dataset.speech.keyframes import audio_keyframes

    g = pd.read_parquet(out / "truth" / "gestures.parquet")
    n_hits = near = 0
    for t in talks:
        audio, sr = sf.read(out / "audio" / f"{t['video']}.wav", dtype="float32")
        beats = g[(g["video"] == t["video"]) & (g["type"] == "Beat")]
        for clip in t["clips"]:
            f0, f1 = clip["start_frame"], clip["end_frame"]
            seg = audio[int(f0 * sr / 25):int(f1 * sr / 25)]
            nz = np.flatnonzero(np.abs(seg) > 0)
            lead = nz[0] // (sr // 25)  # speech starts after the clip's lead-in (on a frame)
            kf, _ = audio_keyframes(seg[lead * (sr // 25):], sr, fps=25)
            kf_frames = f0 + lead + kf
            for hits in beats[beats["segment"] == clip["segment"]]["hits"]:
                for h in hits:
                    n_hits += 1
                    near += np.min(np.abs(kf_frames - h * 25)) <= 1.0
    assert n_hits > 10
    assert near / n_hits >= 0.9


def test_mturk_results_csv_has_the_real_quirks(out):
    raw = (out / "mturk" / "batch_results.csv").read_bytes()
    assert raw.count(b"\r\n") == raw.count(b"\n")  # CRLF line ends, as MTurk downloads have
    text = raw.decode("utf-8")
    rows = list(csv.reader(io.StringIO(text)))
    header, data = rows[0], rows[1:]
    assert tuple(header) == HEADER and header[-2:] == ["Approve", "Reject"]
    assert all(len(r) == len(header) - 2 for r in data)  # rows shorter than the header
    df = pd.read_csv(io.StringIO(text))
    assert df["Approve"].isna().all() and df["Reject"].isna().all()
    date = re.compile(r"^(Mon|Tue|Wed|Thu|Fri|Sat|Sun) (Jan|Feb|Mar|Apr|May|Jun|Jul|Aug|Sep|Oct|Nov|Dec) "
                      r"\d\d \d\d:\d\d:\d\d (PST|PDT) \d{4}$")
    for col in ("CreationTime", "AcceptTime", "SubmitTime", "AutoApprovalTime", "Expiration"):
        assert df[col].map(lambda s: bool(date.match(s))).all(), col
    rate = re.compile(r"^\d{1,3}% \(\d+/\d+\)$")
    for col in ("LifetimeApprovalRate", "Last30DaysApprovalRate", "Last7DaysApprovalRate"):
        assert df[col].map(lambda s: bool(rate.match(s))).all(), col
    assert set(df["AssignmentStatus"]) <= {"Submitted", "Approved", "Rejected"}
    assert "Approved" in set(df["AssignmentStatus"])
    approved = df["AssignmentStatus"] == "Approved"
    assert df.loc[approved, "ApprovalTime"].notna().all() and df.loc[~approved, "ApprovalTime"].isna().all()
    assert df.groupby("WorkerId")["LifetimeApprovalRate"].nunique().max() == 1


def test_mturk_answers_follow_the_hit_format(out):
    df = pd.read_csv(out / "mturk" / "batch_results.csv")
    inp = pd.read_csv(out / "mturk" / "input.csv").set_index("clip_id")
    for _, r in df.iterrows():
        cid = r["Input.clip_id"]
        assert cid in inp.index
        transcript = json.loads(r["Input.transcript"])
        assert transcript == json.loads(inp.loc[cid, "transcript"])
        ans = json.loads(r["Answer.annotation"])
        assert set(ans) == {"spans", "comment"}
        dur = float(inp.loc[cid, "duration"])
        last = 0.0
        for s in ans["spans"]:
            assert set(s) == {"start", "end", "type", "words"}
            assert s["type"] in GESTURE_TYPES and 0 <= s["start"] < s["end"] <= dur + 1e-6
            assert s["start"] >= last - 1e-6
            last = s["end"]
            assert all(0 <= i < len(transcript) for i in s["words"])
            if s["type"] != "Imagistic":
                assert s["words"] == []
        assert all(len(w) == 3 and w[1] <= w[2] for w in transcript)


def test_crowd_truth_and_majority(out):
    truth = json.loads((out / "truth" / "workers.json").read_text())
    df = pd.read_csv(out / "mturk" / "batch_results.csv")
    assert set(df["WorkerId"]) == set(truth["workers"])
    for w in truth["workers"].values():
        m = np.array(w["confusion"])
        assert m.shape == (3, 3) and np.allclose(m.sum(axis=1), 1.0)
        assert w["attention_agreement"]  # every worker met an attention check
    spam = [w for w in truth["workers"].values() if w["spammer"]]
    good = [w for w in truth["workers"].values() if not w["spammer"]]
    assert spam and good
    assert np.mean([w["attention_passed"] for w in good]) > np.mean([w["attention_passed"] for w in spam])
    # answers follow the reliabilities: good workers agree with the truth frame by frame, spammers do not
    gestures = pd.read_parquet(out / "truth" / "gestures.parquet")
    by_worker = {}
    for r in df[~df["Input.clip_id"].str.startswith("attn_")].itertuples(index=False):
        row = dict(zip(df.columns, r))
        g = gestures[gestures["segment"] == row["Input.clip_id"]]
        t0 = g["start"].min()
        grid = np.arange(0.02, g["end"].max() - t0, 0.04)
        true = np.full(len(grid), -1)
        for x in g.itertuples():
            true[(grid >= x.start - t0) & (grid < x.end - t0)] = GESTURE_TYPES.index(x.type)
        ans = np.full(len(grid), -2)
        for s in json.loads(row["Answer.annotation"])["spans"]:
            ans[(grid >= s["start"]) & (grid < s["end"])] = GESTURE_TYPES.index(s["type"])
        by_worker.setdefault(row["WorkerId"], []).append(np.mean(ans == true))
    good_agree = [np.mean(v) for k, v in by_worker.items() if not truth["workers"][k]["spammer"]]
    spam_agree = [np.mean(v) for k, v in by_worker.items() if truth["workers"][k]["spammer"]]
    assert np.mean(good_agree) > 0.6
    if spam_agree:
        assert np.mean(spam_agree) < np.mean(good_agree)


def test_rejected_assignments_carry_time_and_feedback(out):
    clips = []
    gold_like = json.loads((out / "truth" / "attention_gold.json").read_text())
    inp = pd.read_csv(out / "mturk" / "input.csv")
    for r in inp.itertuples():
        if r.clip_id.startswith("attn_"):
            continue
        clips.append({"clip_id": r.clip_id, "video_url": r.video_url, "audio_url": r.audio_url,
                      "duration": float(r.duration), "transcript": json.loads(r.transcript),
                      "spans": next(iter(gold_like.values()))})
    b = simulate_batch(clips, 7, CrowdConfig(spammer_frac=0.3, reject_spammer=1.0))
    df = pd.read_csv(io.StringIO(b.results_csv))
    spammers = {k for k, w in b.workers.items() if w["spammer"]}
    rej = df[df["WorkerId"].isin(spammers)]
    assert len(rej) and (rej["AssignmentStatus"] == "Rejected").all()
    assert rej["RejectionTime"].notna().all() and rej["RequesterFeedback"].notna().all()


class _PlainUnpickler(pickle.Unpickler):
    ALLOWED = {("builtins", n) for n in ("list", "dict", "tuple", "str", "int", "float", "bool")} | {
        ("numpy", "ndarray"), ("numpy", "dtype"), ("numpy._core.multiarray", "_reconstruct"),
        ("numpy.core.multiarray", "_reconstruct")}

    def find_class(self, module, name):
        if (module, name) not in self.ALLOWED:
            raise pickle.UnpicklingError(f"refused {module}.{name}")
        return super().find_class(module, name)


def _plain_load(path):
    return _PlainUnpickler(io.BytesIO(Path(path).read_bytes())).load()


def test_pickles_are_plain_and_well_formed(out):
    c = read_corpus(out)
    split_of = {s.id: s.split for s in c.segments()}
    by_start = {(s.video, int(round(s.start * 25))): s.id for s in c.segments()}
    for split in ("train", "val", "test"):
        data = _plain_load(out / "pickles" / f"ted_gesture_dataset_{split}.pickle")
        assert isinstance(data, list)
        for v in data:
            assert set(v) == {"vid", "clips"}
            for clip in v["clips"]:
                assert set(clip) == {"vid", "start_frame_no", "end_frame_no", "words", "skeletons"}
                n = clip["end_frame_no"] - clip["start_frame_no"]
                assert clip["skeletons"].shape == (n, 24) and clip["skeletons"].dtype == np.float32
                sid = by_start[(clip["vid"], clip["start_frame_no"])]
                assert split_of[sid] == split
                for w, a, b in clip["words"]:
                    assert isinstance(w, str) and clip["start_frame_no"] <= a <= b <= clip["end_frame_no"]
    gt = _plain_load(out / "pickles" / "ted_gesture_type.pickle")
    keys = ["vid_id", "gesture_id", "gesture_type", "start_frame_no", "end_frame_no", "text", "remark",
            "word_timestamp", "skeletons"]
    assert list(gt) == keys and len({len(gt[k]) for k in keys}) == 1
    for i, gid in enumerate(gt["gesture_id"]):
        assert gid.rsplit("_", 1)[0] in split_of and gid.startswith(gt["vid_id"][i] + "_")
        sk = gt["skeletons"][i]
        assert sk.shape == (gt["end_frame_no"][i] - gt["start_frame_no"][i], 25, 3) and np.isfinite(sk).all()
        assert gt["gesture_type"][i] in GESTURE_TYPES
        assert (gt["remark"][i] != "") == (gt["gesture_type"][i] == "Imagistic")
        for w, a, b in gt["word_timestamp"][i]:
            assert a <= b


def test_cli_command_and_stick_video(tmp_path, capsys):
    import cv2

    from tgt_dataset.cli import compose_config
    from tgt_dataset.synth.stage import synth_command

    out = tmp_path / "cli"
    cfg = compose_config("synth", [f"out={out}", "talks=1", "clips_per_talk=1", "workers=1", "video=true",
                                   "video_scale=0.25", "progress=false"])
    synth_command(cfg)
    line = capsys.readouterr().out.strip().splitlines()[-1]
    pattern = rf"synth: 1 talks, 1 segments, \d+ frames, \d+ words, \d+ gestures -> {re.escape(str(out))}"
    assert re.fullmatch(pattern, line)
    (t,) = json.loads((out / "truth" / "talks.json").read_text())["talks"]
    cap = cv2.VideoCapture(str(out / "video" / f"{t['video']}.mp4"))
    n = int(cap.get(cv2.CAP_PROP_FRAME_COUNT))
    ok, frame = cap.read()
    cap.release()
    assert ok and frame.shape == (180, 320, 3) and abs(n - t["n_frames"]) <= 1
