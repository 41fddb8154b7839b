"""The three commands end to end through the lead's CLI (config composition included)."""

import os
import re

import numpy as np
import pandas as pd
import pytest

from tgt_dataset.cli import compose_config
from tgt_dataset.corpus import read_corpus
from tgt_dataset.errors import ArtifactExistsError, TgtError
from tgt_dataset.lifting.stage import eval_lifter_command, lift_command, train_lifter_command
from tgt_dataset.validate import validate_artifact

TINY_CLI = ["hidden=64", "steps_per_epoch=40", "max_epochs=3", "patience=2", "val_poses=300", "stat_poses=2000",
            "threads=1", "batch_size=16", "temporal.channels=16", "temporal.chunk=8"]


@pytest.fixture(scope="module")
def trained(tmp_path_factory, motion_corpus):
    out = tmp_path_factory.mktemp("stage") / "lifter"
    cfg = compose_config("train_lifter", [f"data=[{motion_corpus}]", f"out={out}", *TINY_CLI])
    return cfg, out


def test_train_lifter_command(trained, capsys):
    cfg, out = trained
    train_lifter_command(cfg)
    last = capsys.readouterr().out.strip().splitlines()[-1]
    assert re.fullmatch(r"trained lifter: [\d,]+ parameters, best val MPJPE [\d.]+ mm at epoch \d+ of \d+ "
                        r"\(\d+ s\) -> .*lifter", last)
    for f in ("model.pt", "lifter.json", "loss.png", "history.json", "_stage.json"):
        assert (out / f).is_file()
    assert validate_artifact(out) == []
    with pytest.raises(ArtifactExistsError):
        train_lifter_command(cfg)


def test_lift_command(trained, corpus_2d, tmp_path, capsys):
    _, lifter = trained
    if not (lifter / "model.pt").exists():
        pytest.skip("needs test_train_lifter_command first")
    out = tmp_path / "c3d"
    lift_command(compose_config("lift", [f"corpus={corpus_2d}", f"lifter={lifter}", f"out={out}", "threads=1"]))
    last = capsys.readouterr().out.strip().splitlines()[-1]
    assert re.fullmatch(r"lifted 2 segments, 200 frames \(0 upper-body\), [\d.]+% joints filled, "
                        r"reprojection [\d.]+ px -> .*c3d", last)
    c = read_corpus(out)
    assert validate_artifact(out) == []
    sid = c.segment_ids[0]
    assert set(c.streams(sid)) == {"2d", "3d", "3d_input"}  # the corpus's own 3D kept beside the lifted one
    seq = c.pose(sid, "3d")
    assert seq.skeleton == "canonical" and seq.space == "root_rel_m" and seq.positions.shape == (100, 13, 3)
    assert seq.filled is not None and seq.confidence is not None
    rep = pd.read_parquet(out / "report.parquet")
    assert {"segment", "filled_joints", "reprojection_px", "outliers", "upper_body",
            "truth_p_mpjpe_mm"} <= set(rep.columns)
    assert np.isfinite(rep["truth_p_mpjpe_mm"]).all() and (rep["truth_p_mpjpe_mm"] < 150).all()
    for col in ("truth_mpjpe_mm", "truth_mpjve_mm", "jerk_ratio", "accel_ratio"):
        assert np.isfinite(rep[col]).all() and (rep[col] > 0).all(), col
    assert (rep["truth_frames"] == 100).all()
    assert sorted(p.name for p in (out / "kinect").iterdir()) == ["talk0_0.csv", "talk1_0.csv"]


def test_lift_refuses_an_input_edited_in_place_and_its_overlay_sees_later_edits(trained, corpus_2d, tmp_path):
    """The input's manifest still lists the old sha256s: two shards swapped stop `tgt lift` at the first it
    reads; an overlay lifted from the intact input then reads a word changed in it as an error, in validate
    too."""
    import shutil

    _, lifter = trained
    if not (lifter / "model.pt").exists():
        pytest.skip("needs test_train_lifter_command first")
    corpus = tmp_path / "corpus"
    shutil.copytree(corpus_2d, corpus)
    a, b = sorted((corpus / "poses").glob("*.npz"))
    a.rename(tmp_path / "a.npz")
    b.rename(a)
    (tmp_path / "a.npz").rename(b)
    lift = ["threads=1", "kinect=false", f"lifter={lifter}", f"corpus={corpus}"]
    with pytest.raises(TgtError, match=r"corpus/poses/talk\d_0\.npz: changed since its stage wrote it"):
        lift_command(compose_config("lift", [*lift, f"out={tmp_path / 'swapped'}"]))
    assert not (tmp_path / "swapped").exists()
    b.rename(tmp_path / "b.npz")
    a.rename(b)
    (tmp_path / "b.npz").rename(a)
    lift_command(compose_config("lift", [*lift, f"out={tmp_path / 'c3d'}"]))
    assert validate_artifact(tmp_path / "c3d") == []
    words = pd.read_parquet(corpus / "words.parquet")
    words.loc[0, "text"] = "changed"
    words.to_parquet(corpus / "words.parquet", index=False)
    with pytest.raises(TgtError, match=r"corpus/words\.parquet: changed since its stage wrote it"):
        read_corpus(tmp_path / "c3d")
    assert [p.split(": ")[0] for p in validate_artifact(tmp_path / "c3d")] == [str(corpus / "words.parquet")]


def _other_poses(_same):
    from tgt_dataset.testing import tiny_corpus_data

    return tiny_corpus_data(seed=6, **_REPLACED)


def _other_words(data):
    """The same poses (every shard's sha256 the same), a word changed: only the last check can tell."""
    from dataclasses import replace

    from tgt_dataset.records import WordTiming

    first = data.segments[0]
    words = (WordTiming("changed", first.words[0].start, first.words[0].end),) + first.words[1:]
    data.segments[0] = replace(first, words=words)
    return data


_REPLACED = dict(motion="smooth", sizes=(0.9, 1.0, 1.1), videos=40, gestures_per_segment=4, streams=("3d", "2d"))


@pytest.mark.parametrize("new, error", [
    (_other_poses, r"corpus/poses/talk\d+_0\.npz: changed since its stage wrote it"),
    (_other_words, r"corpus: the corpus was replaced or rewritten while this run read it")])
def test_lift_refuses_an_input_replaced_while_it_runs(trained, tmp_path, new, error):
    """`tgt lift` is stopped (SIGSTOP) once it has opened its input and started its artifact; another run
    replaces the input with overwrite=true; resumed (SIGCONT), the lift ends in one line and writes no overlay
    mixing the two versions: a shard it reads differs from the manifest it opened, or (the poses alike) the
    input's folder and manifest are found replaced before the overlay is written."""
    import signal
    import subprocess
    import sys
    import time

    from tgt_dataset.artifacts import artifact_writer
    from tgt_dataset.corpus import write_corpus
    from tgt_dataset.testing import tiny_corpus_data, write_corpus_artifact

    _, lifter = trained
    if not (lifter / "model.pt").exists():
        pytest.skip("needs test_train_lifter_command first")
    corpus = write_corpus_artifact(tmp_path / "corpus", tiny_corpus_data(seed=5, **_REPLACED), "test_motion")
    out = tmp_path / "c3d"
    proc = subprocess.Popen([sys.executable, "-m", "tgt_dataset.cli", "lift", f"corpus={corpus}",
                             f"lifter={lifter}", f"out={out}", "threads=1", "kinect=false"],
                            cwd=tmp_path, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        deadline = time.monotonic() + 120
        while not list(tmp_path.glob(".c3d.tmp-*")) and proc.poll() is None and time.monotonic() < deadline:
            time.sleep(0.005)
        os.kill(proc.pid, signal.SIGSTOP)
        partial = list(tmp_path.glob(".c3d.tmp-*"))  # 40 videos: the lift is stopped long before it ends
        assert len(partial) == 1 and not (partial[0] / "parent.json").exists(), "the lift was not stopped mid-run"
        with artifact_writer(corpus, "test_motion", overwrite=True) as w:  # the other run
            write_corpus(w, new(tiny_corpus_data(seed=5, **_REPLACED)))
        os.kill(proc.pid, signal.SIGCONT)
        stdout, stderr = proc.communicate(timeout=300)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    last = stderr.strip().splitlines()[-1]
    assert proc.returncode == 1 and "Traceback" not in stderr, stderr[-2000:]
    assert re.search(error, last), last
    assert not out.exists() and not list(tmp_path.glob(".c3d.tmp-*"))


def test_lift_scores_against_a_separate_truth_corpus(trained, corpus_2d, tmp_path, capsys):
    """truth= names another corpus: its 3D of the same segment ids is the truth; an offset start is aligned."""
    from tgt_dataset.corpus import CorpusData
    from tgt_dataset.lifting.stage import truth_scores
    from tgt_dataset.records import PoseSequence
    from tgt_dataset.testing import write_corpus_artifact

    _, lifter = trained
    if not (lifter / "model.pt").exists():
        pytest.skip("needs test_train_lifter_command first")
    data = read_corpus(corpus_2d).load()
    only_2d = {sid: {"2d": st["2d"]} for sid, st in data.poses.items()}
    truth = {sid: {"3d": st["3d"]} for sid, st in data.poses.items()}
    write_corpus_artifact(tmp_path / "c2d", CorpusData(data.segments, only_2d, []), "test_motion")
    write_corpus_artifact(tmp_path / "truth", CorpusData(data.segments, truth, []), "test_motion")
    out = tmp_path / "c3d"
    lift_command(compose_config("lift", [f"corpus={tmp_path / 'c2d'}", f"lifter={lifter}", f"out={out}",
                                         f"truth={tmp_path / 'truth'}", "threads=1", "kinect=false"]))
    text = capsys.readouterr().out.strip().splitlines()
    assert re.match(r"lifted vs true 3D \(2 segments\): MPJPE [\d.]+ mm, P-MPJPE [\d.]+ mm, .*jerk [\d.]+ vs [\d.]+ "
                    r"m/s\^3 \(ratio [\d.]+\), acceleration", text[-2])
    rep = pd.read_parquet(out / "report.parquet")
    assert np.isfinite(rep["truth_p_mpjpe_mm"]).all() and np.isfinite(rep["jerk_ratio"]).all()
    # alignment by start time: the truth shifted by 10 frames scores the lifted frames it covers
    gt = data.poses[data.segments[0].id]["3d"]
    lifted = read_corpus(out).pose(data.segments[0].id, "3d")
    late = PoseSequence(gt.positions[10:], gt.fps, gt.skeleton, gt.space, start=gt.start + 10 / gt.fps)
    a, b = truth_scores(gt, lifted), truth_scores(late, lifted)
    assert a["truth_frames"] == 100 and b["truth_frames"] == 90
    assert b["truth_mpjpe_mm"] == pytest.approx(a["truth_mpjpe_mm"], rel=0.3)
    shifted = PoseSequence(gt.positions[10:], gt.fps, gt.skeleton, gt.space, start=gt.start)  # misaligned
    assert truth_scores(shifted, lifted)["truth_mpjve_mm"] > b["truth_mpjve_mm"]


def test_eval_lifter_command(trained, motion_corpus, tmp_path, capsys):
    _, lifter = trained
    if not (lifter / "model.pt").exists():
        pytest.skip("needs test_train_lifter_command first")
    out = tmp_path / "eval"
    eval_lifter_command(compose_config("eval_lifter", [f"lifter={lifter}", f"input={motion_corpus}",
                                                       "max_poses=400", f"out={out}", "threads=1"]))
    text = capsys.readouterr().out.strip().splitlines()
    assert re.fullmatch(r"MPJPE [\d.]+ P-MPJPE [\d.]+", text[-1])
    assert re.fullmatch(r"MPJVE [\d.]+ mm/frame, jerk ratio [\d.]+, acceleration ratio [\d.]+ \(lifted / true\)",
                        text[-2])
    assert any(line.startswith("MPJVE mm/f") for line in text) and any(line.startswith("jerk ratio") for line in text)
    assert any(line.startswith("l_wrist") for line in text) and any("mean pose" in line for line in text)
    assert (out / "metrics.json").is_file() and (out / "per_joint.parquet").is_file()


def test_eval_rejects_unknown_inputs(trained, tmp_path):
    _, lifter = trained
    bad = tmp_path / "motion.txt"
    bad.write_text("x")
    cfg = compose_config("eval_lifter", [f"lifter={lifter}", f"input={bad}"])
    with pytest.raises(TgtError, match="unknown 3D input"):
        eval_lifter_command(cfg)


def test_unknown_option_fails_loudly(motion_corpus):
    cfg = compose_config("train_lifter", [f"data=[{motion_corpus}]"])
    cfg["hiddne"] = 3
    with pytest.raises(TgtError, match="unknown option"):
        train_lifter_command(cfg)


def test_lift_refuses_a_corpus_without_2d(trained, motion_corpus, tmp_path):
    _, lifter = trained
    if not (lifter / "model.pt").exists():
        pytest.skip("needs test_train_lifter_command first")
    with pytest.raises(TgtError, match="no segment has a 2D"):
        lift_command(compose_config("lift", [f"corpus={motion_corpus}", f"lifter={lifter}", f"out={tmp_path / 'x'}"]))


@pytest.mark.parametrize("model", ["frame", "temporal"])
def test_same_data_and_seed_give_the_same_lifter_bytes(motion_corpus, tmp_path, model):
    outs = []
    for i in range(2):
        out = tmp_path / f"l{i}"
        cli = [f"data=[{motion_corpus}]", f"out={out}", *TINY_CLI, "max_epochs=1", "steps_per_epoch=10",
               f"model={model}"]
        train_lifter_command(compose_config("train_lifter", cli))
        outs.append(out)
    for f in ("model.pt", "lifter.json", "history.json"):
        assert (outs[0] / f).read_bytes() == (outs[1] / f).read_bytes(), f


def test_train_mixes_real_mocap_files_with_synthetic(motion_corpus, realdata, tmp_path):
    """data= may name folders of real 3D motion (here Kinect CSV) beside corpora: each file is a group."""
    out = tmp_path / "mixed"
    train_lifter_command(compose_config("train_lifter", [
        f"data=[{motion_corpus},{realdata / 'kinect_laban' / 'captures'}]", f"out={out}", *TINY_CLI,
        "max_epochs=1", "steps_per_epoch=5", "val_fraction=0.3"]))
    import json
    groups = json.loads((out / "lifter.json").read_text())["data"]
    seen = groups["train_groups"] + groups["val_groups"]
    assert any(g.endswith(".csv") for g in seen) and any("motion/" in g for g in seen)


def test_eval_lift_options_match_the_lift_config():
    """eval lifter's chain runs with exactly `tgt lift`'s defaults unless told otherwise."""
    from dataclasses import asdict

    from tgt_dataset.lifting.lift import LiftParams
    from tgt_dataset.presets import resolve
    ev = compose_config("eval_lifter", [])["lift"]
    lift = resolve("lift", compose_config("lift", []))  # the default preset's smooth_3d (lift.yaml: null)
    assert dict(ev) == asdict(LiftParams()) == {k: lift[k] for k in asdict(LiftParams())}
