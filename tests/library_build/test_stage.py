import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from library_build.library import load_libraries, read_manifest
from library_build.stage import build_libraries, summary_line
from tgt_dataset.artifacts import read_stage, read_table
from tgt_dataset.errors import ArtifactExistsError, TgtError
from tgt_dataset.testing import LIBRARY_CORPUS, hash_embed, tiny_corpus
from tgt_dataset.validate import validate_artifact

ROOT = Path(__file__).resolve().parents[2]
TGT = Path(sys.executable).with_name("tgt")


def test_layout_provenance_and_manifest(built):
    out, stats = built
    m = read_manifest(out)
    assert set(m["libraries"]) == {"imagistic", "beat", "no_gesture"} and m["fps"] == 25.0
    assert read_stage(out)["stage"] == "build-libraries"
    for name in ("imagistic", "beat", "no_gesture"):
        sub = out / name
        for f in ("entries.parquet", "motion.npz", "stats.json", "rejects.parquet", "_stage.json"):
            assert (sub / f).is_file(), f"{name}/{f}"
        assert read_stage(sub)["stage"] == f"build-libraries:{name}"
        assert validate_artifact(sub) == []
    assert validate_artifact(out) == []
    assert (out / "imagistic" / "clusters.parquet").is_file() and (out / "imagistic" / "embeddings.npz").is_file()
    assert "left out" in (out / "report.md").read_text()
    total = sum(stats[n]["entries"] for n in stats)
    assert total == 108  # every gesture of the test corpus passes screening


def test_summary_line_form(built):
    _, stats = built
    line = summary_line(stats)
    s = stats
    assert line == (f"imagistic {s['imagistic']['entries']} in {s['imagistic']['clusters']} clusters, "
                    f"beat {s['beat']['entries']}, no-gesture {s['no_gesture']['entries']}, "
                    f"purity {s['imagistic']['agreement']['purity']:.3f}")
    del_concepts = {k: dict(v) for k, v in stats.items()}
    del_concepts["imagistic"].pop("agreement")
    assert "purity" not in summary_line(del_concepts)
    assert summary_line({"beat": stats["beat"]}) == f"beat {stats['beat']['entries']}"


def test_refuses_to_overwrite_and_builds_one_library(built, corpus_dir, tmp_path):
    out, _ = built
    with pytest.raises(ArtifactExistsError):
        build_libraries(corpus_dir, out, embed=hash_embed, progress=False)
    one = build_libraries(corpus_dir, tmp_path / "beat_only", ["beat"], progress=False)
    assert set(one) == {"beat"}
    libs = load_libraries(tmp_path / "beat_only")
    assert libs.has("beat") and not libs.has("imagistic")
    with pytest.raises(TgtError, match="not built"):
        libs.imagistic
    with pytest.raises(TgtError, match="unknown library"):
        build_libraries(corpus_dir, tmp_path / "x", ["beats"], progress=False)


def test_rejects_name_what_was_left_out(tmp_path):
    corpus = tiny_corpus(tmp_path / "c", **{**LIBRARY_CORPUS, "videos": 1, "seed": 1,
                                            "missing_every": 3})  # a third of the frames lose a wrist
    stats = build_libraries(corpus, tmp_path / "libs", embed=hash_embed, progress=False)
    for name in ("beat", "no_gesture", "imagistic"):
        rej = read_table(tmp_path / "libs" / name / "rejects.parquet")
        assert stats[name]["entries"] == 0
        assert set(rej["reason"]) == {"missing_joints"} and len(rej) == 12
    report = (tmp_path / "libs" / "report.md").read_text()
    assert "missing_joints" in report


def test_short_and_long_gestures_are_rejected(tmp_path):
    from library_build.clips import Limits
    corpus = tiny_corpus(tmp_path / "c", **{**LIBRARY_CORPUS, "videos": 1, "seed": 3})
    stats = build_libraries(corpus, tmp_path / "libs", ["no_gesture"], progress=False,
                            limits={"no_gesture": Limits(min_frames=35, max_frames=50)})
    rej = read_table(tmp_path / "libs" / "no_gesture" / "rejects.parquet")
    entries = read_table(tmp_path / "libs" / "no_gesture" / "entries.parquet")
    assert set(rej["reason"]) == {"too_short", "too_long"}
    assert entries["n_frames"].between(35, 50).all() and stats["no_gesture"]["entries"] == len(entries)
    assert len(entries) + len(rej) == 12


def test_cli_with_the_tiny_encoder(corpus_dir, tmp_path):
    out = tmp_path / "libs"
    env = dict(os.environ, HF_HUB_OFFLINE="1", TRANSFORMERS_OFFLINE="1")
    r = subprocess.run([str(TGT), "build-libraries", f"corpus={corpus_dir}", f"out={out}", "encoder=tiny",
                        "imagistic.k_min=2", "imagistic.k_max=12", "progress=false", "log_level=WARNING"],
                       capture_output=True, text=True, env=env, cwd=tmp_path, timeout=300)
    assert r.returncode == 0, r.stderr
    last = r.stdout.strip().splitlines()[-1]
    assert last.startswith("imagistic 36 in ") and ", beat 36, no-gesture 36, purity " in last
    m = json.loads((out / "manifest.json").read_text())
    assert m["encoder"] == "tiny"
    libs = load_libraries(out)
    emb = np.load(out / "imagistic" / "embeddings.npz")["embeddings"]
    assert emb.shape == (36, 32)  # the tiny BERT's width
    word = libs.imagistic.words["word"].iloc[0]
    res = libs.imagistic.query([word], f"the {word} is here", rng=0)
    assert res[0].detail["similarity"] > 0.5


def test_handler_checks_its_options(corpus_dir, tmp_path):
    from library_build.stage import build_libraries_command
    from tgt_dataset.cli import compose_config

    cfg = compose_config("build_libraries", [f"corpus={corpus_dir}", f"out={tmp_path / 'o'}"])
    assert cfg["imagistic"]["k"] is None and cfg["library"] == "all"
    with pytest.raises(TgtError, match="bogus"):
        build_libraries_command(dict(cfg, bogus=1))
    with pytest.raises(TgtError, match=r"unknown option\(s\) imagistic\.kk; accepted: .*imagistic\.k_max"):
        build_libraries_command(dict(cfg, imagistic=dict(cfg["imagistic"], kk=3)))
    with pytest.raises(TgtError, match="limits"):
        build_libraries_command(dict(cfg, limits={"beats": {}}))
    assert not (tmp_path / "o").exists()
