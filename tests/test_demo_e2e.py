"""End to end: `tgt demo` on the tiny preset, then what a robot developer and a dataset user do with it."""

import json
import subprocess
import sys

import numpy as np
import pytest

TGT = [sys.executable, "-m", "tgt_dataset.cli"]


@pytest.fixture(scope="module")
def demo(tmp_path_factory):
    work = tmp_path_factory.mktemp("demo") / "work"
    r = subprocess.run(TGT + ["demo", f"work={work}", "preset=tiny", "talks=3", "eval_segments=3"],
                       capture_output=True, text=True, timeout=1500)
    assert r.returncode == 0, (r.stdout[-3000:], r.stderr[-3000:])
    return work, r.stdout


def test_demo_runs_every_stage(demo):
    work, out = demo
    for line in ("synth: 3 talks", "ingested ", "lifted ", "imported ", "aggregated ", "imagistic ",
                 "generated ", "released 0.1.0", "demo finished", "| ours |", "exported ", "BEAT takes"):
        assert line in out, line
    for rel in ("synth/corpus", "corpus", "corpus3d", "annotated", "text_annotated", "models/lifter",
                "models/classifier", "models/word_selector", "libraries/manifest.json", "eval/report.md",
                "releases/0.1.0", "exports/beat/takes.csv", "beat_corpus/gestures.parquet",
                "eval/classifier_beat/report.json"):
        assert (work / rel).exists(), rel


def test_workspace_artifacts_validate(demo):
    work, _ = demo
    for rel in ("corpus", "corpus3d", "annotated"):
        r = subprocess.run(TGT + ["validate", str(work / rel)], capture_output=True, text=True, timeout=300)
        assert r.returncode == 0, r.stdout + r.stderr
    r = subprocess.run(TGT + ["release", "verify", f"path={work / 'releases' / '0.1.0'}"], capture_output=True,
                       text=True, timeout=300)
    assert r.returncode == 0 and r.stdout.startswith("ok:"), r.stdout + r.stderr


def test_generated_files_open_in_their_tools(demo):
    from tgt_dataset.motion.scores import read_score

    work, _ = demo
    out = work / "generated" / "demo_0"
    score = read_score(out / "score.laban.json")
    assert len(score) >= 2
    bvhio = pytest.importorskip("bvhio")
    bvh = bvhio.readAsBvh(str(out / "motion.bvh"))
    m = np.load(out / "motion.npz")
    assert bvh.FrameCount == m["positions"].shape[0]
    rows = (out / "motion_kinect.csv").read_text().splitlines()
    assert len(rows) == m["positions"].shape[0] and len(rows[0].split(",")) == 102
    assert (out / "motion.rrd").stat().st_size > 1000 and (out / "speech.wav").is_file()
    st = json.loads((out / "motion_stats.json").read_text())  # against the libraries' corpus
    assert st["acceleration_ratio"] > 0 and 0 <= st["speed_hellinger"] <= 1


def test_generated_motion_follows_the_plan(demo):
    work, _ = demo
    out = work / "generated" / "demo_1"
    plan = json.loads((out / "plan.json").read_text())
    m = np.load(out / "motion.npz")
    pos, fps = m["positions"], float(m["fps"])
    # (beats landing on audio keyframes: tests/generate, where the plan surely has beats; the demo's often has none)
    # spans tile the speech in order
    ends = [(s["start_frame"], s["end_frame"]) for s in plan["spans"]]
    assert ends[0][0] == 0 and all(a[1] == b[0] for a, b in zip(ends, ends[1:]))
    # no jumps between merged gestures: joint speed stays within human range
    speed = np.linalg.norm(np.diff(pos, axis=0), axis=-1) * fps
    assert np.nanmax(speed) < 6.0
    # every spoken word of the demo's second sentence is in the plan, in order, with a type and a time
    import yaml

    from tgt_dataset.cli import CONFIG_DIR

    sentence = yaml.safe_load((CONFIG_DIR / "demo.yaml").read_text())["sentences"][1]
    assert [w["word"].lower() for w in plan["words"]] == sentence.lower().split()
    assert all(w["type"] in ("Beat", "Imagistic", "No-Gesture") for w in plan["words"])
    assert all(a["end"] <= b["start"] + 1e-3 for a, b in zip(plan["words"], plan["words"][1:]))


def test_generate_after_demo_needs_only_the_workspace(demo, tmp_path):
    work, _ = demo
    r = subprocess.run(TGT + ["generate", f"work={work}", "text='Look at this huge wall'", f"out={tmp_path / 'g'}",
                              "video=false"], capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stderr[-2000:]
    last = r.stdout.strip().splitlines()[-1]
    assert last.startswith("generated ") and "s of motion for 5 words in" in last and last.endswith(" ms")
    for method in ("random", "robot"):
        r = subprocess.run(TGT + ["generate", f"work={work}", "text='Look at this huge wall'", f"method={method}",
                                  f"out={tmp_path / method}", "video=false", "recording=false"],
                           capture_output=True, text=True, timeout=600)
        if method == "robot" and "robot_library" in r.stderr:
            pytest.skip("../shared/realdata/robot_library is absent: the robot baseline needs it")
        assert r.returncode == 0, r.stderr[-2000:]


def test_demo_refuses_a_used_workspace(demo):
    work, _ = demo
    r = subprocess.run(TGT + ["demo", f"work={work}", "preset=tiny"], capture_output=True, text=True, timeout=300)
    assert r.returncode == 1 and "is not empty" in r.stderr and "Traceback" not in r.stderr


def test_eval_motion_gives_intervals_and_comparisons(demo):
    work, _ = demo
    m = json.loads((work / "eval" / "metrics.json").read_text())
    assert m["bootstrap"]["draws"] == 1000
    for condition, res in m["results_ci95"].items():
        for system, ci in res.items():
            for k, (lo, hi) in ci.items():
                point = m["results"][condition][system].get(k)
                assert lo <= hi, (condition, system, k)
                # distances between distributions (Fréchet, Hellinger) are biased upwards on resampled clips
                if point is not None and k not in ("fgd", "fgd_g", "fgd_k", "speed_hellinger"):
                    assert lo - 1e-9 <= point <= hi + 1e-9 or lo == hi, (condition, system, k, point, lo, hi)
    pairs = {(c["condition"], c["a"], c["b"], c["measure"]) for c in m["comparisons"]}
    assert ("text", "ours", "random", "fgd") in pairs and ("speech", "ours", "random", "fgd_k") in pairs
    assert all(c["better"] in (c["a"], c["b"], "neither") for c in m["comparisons"])
    assert "Differences with 95 % intervals" in (work / "eval" / "report.md").read_text()
    ours = m["results"]["speech"]["ours"]
    assert 0.0 <= ours["type_f1_words"] <= 1.0 and "type_f1_mismatched" in ours and "concept_accuracy" in ours
    assert "type_f1_words" not in m["results"]["speech"].get("robot", {})
    shares = m["type_shares"]["speech"]["ours"]
    assert abs(sum(shares["shown"].values()) - 1) < 1e-6 and abs(sum(shares["truth"].values()) - 1) < 1e-6
