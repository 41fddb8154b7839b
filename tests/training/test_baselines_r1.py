"""The paper's comparison systems (training/motion_baselines.py): `tgt train baseline name=yoon2019|gesticulator`
on a tiny synthetic corpus, then both as systems of `tgt eval motion` and `tgt study export` on held-out clips
(another seed), on the evaluation skeleton and frame rate; a missing, foreign or unseen-check-failing model folder
is one line."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from tgt_dataset.cli import main, run

SMALL = ["encoder=tiny", "epochs=1", "progress=false", "yoon2019.hidden=32", "yoon2019.batch_size=16",
         "gesticulator.first_l_sz=32", "gesticulator.full_speech_enc_dim=48", "gesticulator.speech_enc_frame_dim=16",
         "gesticulator.batch_size=16", "gesticulator.n_epochs_with_no_autoregression=0"]


@pytest.fixture(scope="module")
def trained(tmp_path_factory):
    root = tmp_path_factory.mktemp("baselines_r1")
    for name, seed in (("train", 3), ("heldout", 9)):
        run(["synth", f"out={root / name}", "talks=1", "clips_per_talk=3", f"seed={seed}", f"work={root}",
             "progress=false"])
    work = root / "work"
    for name in ("yoon2019", "gesticulator"):
        run(["train", "baseline", f"name={name}", f"corpus={root / 'train' / 'corpus'}",
             f"audio_dir={root / 'train' / 'audio'}", f"work={work}", *SMALL])
    return root, work


def _one_line_error(capsys, argv) -> str:
    capsys.readouterr()
    with pytest.raises(SystemExit) as e:
        main(argv)
    assert e.value.code != 0
    lines = [ln for ln in capsys.readouterr().err.strip().splitlines() if ln.startswith("tgt:")]
    assert len(lines) == 1, lines
    return lines[0]


def test_bone_directions_and_lengths_give_back_the_skeleton():
    from training.motion_baselines import bone_directions, bone_lengths, positions_from

    from library_build.generate import rest_pose

    rng = np.random.default_rng(0)

    m = np.repeat(rest_pose(np.r_[0, np.full(12, 0.2)])[None], 20, axis=0)
    m[:, 7] += rng.normal(0, 0.05, (20, 3))  # a moving wrist: its forearm changes length too
    lengths = bone_lengths([m])
    back = positions_from(bone_directions(m), lengths)
    assert back.shape == (20, 13, 3) and np.allclose(back[:, 0], 0)
    d = back[:, 7] - back[:, 6]  # the forearm keeps its direction, at the median length
    assert np.allclose(np.linalg.norm(d, axis=1), lengths[6], atol=1e-5)  # bone 6: the l_elbow -> l_wrist
    u = (m[:, 7] - m[:, 6]) / np.linalg.norm(m[:, 7] - m[:, 6], axis=1, keepdims=True)
    assert np.allclose(d / np.linalg.norm(d, axis=1, keepdims=True), u, atol=1e-5)
    assert np.allclose(back[:, :6], m[:, :6], atol=1e-5)  # unchanged bones: the same joints


def test_train_writes_a_model_folder_with_what_it_saw(trained):
    from tgt_dataset.artifacts import read_stage
    from tgt_dataset.corpus import read_corpus
    from training.motion_baselines import load

    root, work = trained
    train_ids = {s.id for s in read_corpus(root / "train" / "corpus").segments()}
    for name in ("yoon2019", "gesticulator"):
        folder = work / "models" / "baselines" / name
        assert read_stage(folder)["stage"] == "train_baseline"
        cfg = json.loads((folder / "config.json").read_text())
        assert cfg["name"] == name and cfg["fps"] == 25.0 and cfg["encoder"] == "tiny"
        seen = json.loads((folder / "segments.json").read_text())
        assert seen["segments"] and set(seen["segments"]) <= train_ids
        model = load(folder, name)
        from evaluation.stage import segment_speech

        seg = read_corpus(root / "heldout" / "corpus").segments()[0]
        audio, sr, words = segment_speech(root / "heldout" / "audio", seg)
        m = model.motion(audio, sr, words, len(audio) / sr)
        assert m.shape == (int(round(len(audio) / sr * 25)), 13, 3) and np.isfinite(m).all()
        bones = np.linalg.norm(m[:, 6] - m[:, 5], axis=1)  # l_shoulder -> l_elbow at the trained length
        assert np.allclose(bones, cfg["bone_lengths"][5], atol=1e-4)


def test_eval_motion_scores_both_baselines_on_held_out_clips(trained):
    root, work = trained
    out = root / "eval"
    run(["eval", "motion", f"corpus={root / 'heldout' / 'corpus'}", f"audio_dir={root / 'heldout' / 'audio'}",
         f"work={work}", "systems=[ground_truth,yoon2019,gesticulator]", "conditions=[speech]", "bootstrap=0",
         "fgd_seeds=null", f"out={out}"])
    metrics = json.loads((out / "metrics.json").read_text())
    res = metrics["results"]["speech"]
    for name in ("yoon2019", "gesticulator"):
        assert np.isfinite(res[name]["fgd"]) and res[name]["fgd"] > 0
        assert metrics["baselines"][name].endswith(f"models/baselines/{name}")
        assert metrics["held_out"]["checked"][f"{name}_model"] > 0
    assert "| yoon2019 |" in (out / "report.md").read_text()


def test_eval_refuses_clips_a_baseline_was_trained_on(trained, capsys):
    root, work = trained
    line = _one_line_error(capsys, ["eval", "motion", f"corpus={root / 'train' / 'corpus'}",
                                    f"audio_dir={root / 'train' / 'audio'}", f"work={work}",
                                    "systems=[ground_truth,yoon2019]", "conditions=[speech]",
                                    f"out={root / 'eval_seen'}"])
    assert "yoon2019 model" in line and "has seen them" in line


def test_missing_or_foreign_model_folder_is_one_line(trained, capsys):
    root, work = trained
    base = ["eval", "motion", f"corpus={root / 'heldout' / 'corpus'}", f"audio_dir={root / 'heldout' / 'audio'}",
            "conditions=[speech]", f"out={root / 'eval_bad'}"]
    line = _one_line_error(capsys, base + [f"work={root / 'empty'}", "systems=[ground_truth,gesticulator]"])
    assert "no model folder" in line and "tgt train baseline name=gesticulator" in line
    line = _one_line_error(capsys, base + [f"work={work}", "systems=[ground_truth,yoon2019]",
                                           f"baselines.yoon2019={work / 'models' / 'baselines' / 'gesticulator'}"])
    assert "not of 'yoon2019'" in line
    line = _one_line_error(capsys, base + [f"work={work}", "systems=[ground_truth,yoon2019]",
                                           f"baselines.yoon2019={root / 'train' / 'corpus'}"])
    assert "not a `tgt train baseline` model folder" in line


def test_study_export_produces_baseline_motion(trained):
    from evaluation.study.stage import StudyExportOptions
    from evaluation.study.systems import corpus_items, parse_systems, produce
    from tgt_dataset.corpus import read_corpus
    from tgt_dataset.params import build_params

    root, work = trained
    o = build_params(StudyExportOptions, {"corpus": str(root / "heldout" / "corpus"), "libraries": "", "classifier": "",
                                          "word_selector": "", "audio_dir": str(root / "heldout" / "audio"),
                                          "out": str(root / "study"), "work": str(work)}, "study export")
    corpus = read_corpus(o.corpus)
    items, segs = corpus_items(corpus, o.audio_dir, "all", 2, 0)
    specs = parse_systems(["ground_truth", "yoon2019", "gesticulator"])
    out = produce(o, specs, items, segs, corpus, 25.0, 0)
    for name in ("yoon2019", "gesticulator"):
        assert [len(m) for m in out[name]] == [int(round(i.duration * 25)) for i in items]
        assert all(m.shape[1:] == (13, 3) for m in out[name])
