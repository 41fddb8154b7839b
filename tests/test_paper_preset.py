"""`preset=paper` on every stage the paper or its authors' release fixes (issue 29, docs/reproducing.md): the preset
fills only the keys left null, the choices land in each artifact's `_stage.json`, and `tgt demo preset=paper`
passes the preset to every such stage. The stages run at tiny sizes on the test corpora (seconds each)."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from tgt_dataset.cli import compose_config, handler_of
from tgt_dataset.errors import TgtError
from tgt_dataset.presets import resolve
from tgt_dataset.testing import LIBRARY_CORPUS, one_torch_thread, tiny_corpus

TINY_LIFTER = ["hidden=64", "steps_per_epoch=20", "max_epochs=2", "patience=2", "val_poses=200", "stat_poses=1000",
               "threads=1"]
TINY_TEXT = ["encoder=tiny", "progress=false", "epochs=1", "augmentation.factor=1"]


def stage_config(folder) -> dict:
    return json.loads((Path(folder) / "_stage.json").read_text())["config"]


def run(command: str, overrides: list[str]) -> None:
    handler_of(command)(compose_config(command.replace(" ", "_").replace("-", "_"), overrides))


@pytest.fixture(scope="module", autouse=True)
def one_thread():
    """Tiny networks on a shared 2-core machine run several times faster on one thread."""
    with one_torch_thread():
        yield


# -- the preset table --------------------------------------------------------------------------------------
def test_paper_fills_only_the_keys_left_null():
    lifter = resolve("train lifter", compose_config("train_lifter", ["preset=paper"]))
    assert (lifter["model"], lifter["residual"], lifter["xy_from_2d"]) == ("frame", False, False)
    given = resolve("train lifter", compose_config("train_lifter", ["preset=paper", "model=temporal"]))
    assert given["model"] == "temporal" and given["residual"] is False  # the user's key is kept
    default = resolve("train lifter", compose_config("train_lifter", []))
    assert (default["preset"], default["model"], default["residual"]) == ("default", "temporal", True)

    clf = resolve("train classifier", compose_config("train_classifier", ["preset=paper"]))
    assert (clf["window"], clf["calibration"], clf["class_weights"]) == (5, "none", "none")
    assert resolve("train classifier", compose_config("train_classifier", []))["window"] == "auto"
    assert resolve("train word-selector", compose_config("train_word_selector", ["preset=paper"]))["aligner"] == 0
    assert resolve("lift", compose_config("lift", ["preset=paper"]))["smooth_3d"] == "none"
    assert resolve("lift", compose_config("lift", []))["smooth_3d"] == "whittaker"
    libs = resolve("build-libraries", compose_config("build_libraries", ["preset=paper"]))
    assert libs["imagistic"]["k"] == 34 and libs["imagistic"]["k_min"] == 10
    assert resolve("build-libraries", compose_config("build_libraries", []))["imagistic"]["k"] is None

    hl = resolve("study export", compose_config("study_export", ["preset=paper"]))
    assert (hl["segments"], hl["clip_s"], hl["audio"]) == (30, 10.0, False)  # human-likeness muted
    ap = resolve("study export", compose_config("study_export", ["preset=paper", "question=appropriateness"]))
    assert ap["audio"] is True
    d = resolve("study export", compose_config("study_export", []))
    assert (d["segments"], d["clip_s"], d["audio"]) == (8, None, True)
    # the robot study (ours against the robot baseline) is drawn on the robot under the paper's preset only
    assert hl["figure"] == "avatar" and d["figure"] == "avatar"
    robot = ["preset=paper", "systems=[ours,robot]", "design=pairwise"]
    assert resolve("study export", compose_config("study_export", robot))["figure"] == "robot"
    assert resolve("study export", compose_config("study_export", robot[1:]))["figure"] == "avatar"
    assert resolve("study export", compose_config("study_export", robot + ["figure=avatar"]))["figure"] == "avatar"
    assert resolve("study analyze", compose_config("study_analyze", ["preset=paper"]))["test"] == "anova_tukey"
    assert resolve("study analyze", compose_config("study_analyze", []))["test"] == "wilcoxon_holm"
    with pytest.raises(TgtError, match="unknown preset 'papr'"):
        resolve("lift", {"preset": "papr"})


def test_study_items_are_the_segments_nearest_the_clip_length(tmp_path):
    from tgt_dataset.corpus import read_corpus
    from tgt_dataset.testing import tiny_corpus_data, write_corpus_artifact
    from evaluation.study.systems import corpus_items

    data = tiny_corpus_data(videos=6, gestures_per_segment=3, gesture_s=(0.6, 3.0), splits=("test",), seed=3)
    corpus = read_corpus(write_corpus_artifact(tmp_path / "c", data, "test"))
    audio = tmp_path / "audio"
    audio.mkdir()
    import soundfile as sf
    for seg in corpus.segments():
        sf.write(str(audio / f"{seg.video}.wav"), np.zeros(int(16000 * (seg.end + 1)), np.float32), 16000)
    durations = {s.id: s.duration for s in corpus.segments()}  # 3.96 6.0 3.96 4.44 4.0 5.24 s
    items, _ = corpus_items(corpus, audio, "all", 3, seed=0, target_s=4.8)
    assert sorted(i.id for i in items) == ["talk3_0", "talk4_0", "talk5_0"]
    assert all(abs(durations[i.id] - 4.8) < 0.81 for i in items)


# -- the stages at tiny sizes --------------------------------------------------------------------------------
@pytest.fixture(scope="module")
def corpus(tmp_path_factory) -> Path:
    """3D, the 2D a camera sees of it, words and typed gestures (one split: the stages re-split)."""
    return tiny_corpus(tmp_path_factory.mktemp("paper") / "corpus", streams=("3d", "2d"), **LIBRARY_CORPUS)


@pytest.fixture(scope="module")
def work(tmp_path_factory, corpus) -> Path:
    """train lifter, lift, train classifier, train word-selector, build-libraries, generate: all preset=paper."""
    w = tmp_path_factory.mktemp("paper") / "work"
    common = [f"work={w}", "preset=paper"]
    run("train lifter", common + [f"data=[{corpus}]", *TINY_LIFTER])
    run("lift", common + [f"corpus={corpus}", "threads=1", "kinect=false"])
    run("train classifier", common + [f"corpus={corpus}", *TINY_TEXT])
    run("train word-selector", common + [f"corpus={corpus}", *TINY_TEXT[:3]])
    run("build-libraries", common + [f"corpus={corpus}", "encoder=tiny", "progress=false"])
    run("generate", common + ["text=the ball was big", "tts=espeak", "video=false", "recording=false",
                              f"out={w}/generated/paper"])
    return w


def test_each_stage_records_the_papers_choices(work):
    from tgt_dataset.workspace import work_path

    lifter = work_path(work, "lifter")
    c = stage_config(lifter)
    assert (c["preset"], c["model"], c["residual"], c["xy_from_2d"], c["batch_size"]) == ("paper", "frame", False,
                                                                                           False, 64)
    assert json.loads((lifter / "lifter.json").read_text())["model"] == "martinez2017"

    c = stage_config(work_path(work, "lifted"))
    assert (c["preset"], c["smooth_3d"], c["smooth_2d"]) == ("paper", "none", "none")

    clf = work_path(work, "classifier")
    c = stage_config(clf)
    assert (c["preset"], c["window"], c["calibration"], c["class_weights"]) == ("paper", 5, "none", "none")
    assert json.loads((clf / "config.json").read_text())["smoothing_window"] == 5  # fixed, not chosen

    c = stage_config(work_path(work, "word_selector"))
    assert (c["preset"], c["aligner"], c["class_weights"], c["texts"]) == ("paper", 0, "none", "with_remark")

    libs = work_path(work, "libraries")
    c = stage_config(libs)
    assert c["preset"] == "paper" and c["imagistic"]["k"] == 34
    stats = json.loads((libs / "imagistic" / "stats.json").read_text())
    assert stats["criterion"] == "fixed"  # not the silhouette's k (fewer gestures than 34 here: one each)

    c = stage_config(work / "generated" / "paper")
    assert (c["preset"], c["window"], c["sample"], c["join"], c["blend"]) == ("paper", 5, "cluster", "linear", 7)


def test_lift_paper_refuses_a_temporal_lifter(corpus, tmp_path):
    from tgt_dataset.lifting.packaged import packaged_lifter_dir

    with pytest.raises(TgtError, match="preset=paper.*frame-wise"):
        run("lift", [f"work={tmp_path}", "preset=paper", f"corpus={corpus}", f"lifter={packaged_lifter_dir()}",
                     f"out={tmp_path}/x"])
    assert not (tmp_path / "x").exists()


# -- the demo ------------------------------------------------------------------------------------------------
def test_demo_paper_passes_the_preset_to_every_stage_that_has_one(tmp_path):
    from tgt_dataset.demo import DemoOptions, demo_steps

    steps = demo_steps(DemoOptions(work=str(tmp_path), preset="paper", size="tiny", talks=3))
    with_preset = {name for name, o in steps if "preset=paper" in o}
    assert with_preset == {"train lifter", "lift", "train classifier", "train word-selector", "build-libraries",
                           "generate", "eval motion", "study export", "study analyze"}
    lifter = dict(steps)["train lifter"]
    assert "batch_size=32" not in lifter and "hidden=128" in lifter  # tiny size, the paper's batch
    full = dict(demo_steps(DemoOptions(work=str(tmp_path), preset="paper")))
    assert "batch_size=32" not in full["train lifter"] and "hidden=128" not in full["train lifter"]
    # preset=tiny is still the tiny size with this project's choices
    tiny = demo_steps(DemoOptions(work=str(tmp_path), preset="tiny", talks=3))
    assert not any("preset=paper" in o for _, o in tiny)
    assert [n for n, _ in tiny] == [n for n, _ in steps] and "hidden=128" in dict(tiny)["train lifter"]
    with pytest.raises(TgtError, match="demo: preset must be one of default, paper, tiny"):
        demo_steps(DemoOptions(work=str(tmp_path), preset="papr"))


@pytest.mark.slow
def test_demo_paper_workspace_shows_every_paper_choice(tmp_path):
    """The whole chain at the tiny size (about 2 minutes on 2 shared cores): every paper choice in `_stage.json`."""
    import subprocess
    import sys

    work = tmp_path / "work"
    r = subprocess.run([sys.executable, "-m", "tgt_dataset.cli", "demo", f"work={work}", "preset=paper", "size=tiny",
                        "talks=3", "eval_segments=3"], capture_output=True, text=True, timeout=900)
    assert r.returncode == 0, (r.stdout[-3000:], r.stderr[-3000:])
    expect = {"models/lifter": {"model": "frame", "residual": False, "xy_from_2d": False, "batch_size": 64},
              "corpus3d": {"smooth_3d": "none"},
              "models/classifier": {"window": 5, "calibration": "none", "class_weights": "none"},
              "models/word_selector": {"aligner": 0, "class_weights": "none", "texts": "with_remark"},
              "generated/demo_0": {"window": 5, "sample": "cluster", "join": "linear", "blend": 7},
              "eval": {}}
    for rel, keys in expect.items():
        c = stage_config(work / rel)
        assert c["preset"] == "paper", rel
        assert {k: c[k] for k in keys} == keys, rel
    assert stage_config(work / "libraries")["imagistic"]["k"] == 34
    # the study: the paper's clip length and muted human-likeness (tiny: 4 clips, not 30), its ANOVA + Tukey
    study = stage_config(work / "study")
    assert (study["preset"], study["clip_s"], study["audio"], study["segments"]) == ("paper", 10.0, False, 4)
    assert stage_config(work / "study" / "analysis")["test"] == "anova_tukey"
    assert "Tukey HSD" in (work / "study" / "analysis" / "report.md").read_text()
    assert json.loads((work / "models" / "lifter" / "lifter.json").read_text())["model"] == "martinez2017"
