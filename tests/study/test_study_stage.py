"""`tgt study export|simulate|import|analyze` end to end on a tiny study, blinding, the attention checks, the
exclusions and the one-line errors."""

from __future__ import annotations

import csv
import json
import re
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from evaluation.study.design import CheckParams, build_design
from tgt_dataset.cli import main, run

from .conftest import export_args

TRUTH = "truth={ground_truth: 70, lively: 50, calm: 30}"


def _cli_error(capsys, argv) -> str:
    capsys.readouterr()
    with pytest.raises(SystemExit) as e:
        main(argv)
    assert e.value.code != 0
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1
    return err


def test_export_layout_and_blinding(parallel_study):
    s = parallel_study
    key = json.loads((s / "private" / "key.json").read_text())
    assert key["systems"] == ["ground_truth", "lively", "calm"]
    stimuli = key["stimuli"]
    assert len(stimuli) == 4 * 3 + 1 + 1  # every (item, system), one mismatched, one given-rating stimulus
    assert sorted(p.name for p in (s / "media").iterdir()) == sorted(f"{sid}.mp4" for sid in stimuli)
    # nothing a worker sees names a system, an item or a check
    secrets = ["ground_truth", "lively", "calm", "mismatch", "talk0_0", "expected", "given"]
    seen = [s / "hit.html", s / "input.csv"] + sorted((s / "preview").iterdir()) + sorted((s / "question").iterdir())
    for f in seen:
        text = f.read_text()
        for word in secrets:
            assert word not in text, (f, word)
    assert not any(w in p.name for p in (s / "media").iterdir() for w in secrets)
    # the HIT page is self-contained: no script, style or link fetched from elsewhere
    page = (s / "hit.html").read_text()
    assert not re.search(r"<(script|link|img)[^>]+(src|href)=", page)
    assert "${session_id}" in page and "${pages}" in page
    rows = list(csv.DictReader(open(s / "input.csv")))
    assert [r["session_id"] for r in rows] == [x["session"] for x in key["sessions"]]
    orders = [[p["page"] for p in json.loads(r["pages"])] for r in rows]
    assert len({tuple(o) for o in orders}) > 1  # randomised per session
    for o, sess in zip(orders, key["sessions"]):
        assert sorted(o) == sorted(key["pages"])  # every page in every session
        assert key["pages"][o[0]]["kind"] != "check"  # a check page is never first
    stim_orders = {tuple(p["stimuli"]) for sess in key["sessions"] for p in sess["pages"]
                   if key["pages"][p["page"]]["kind"] == "rating"}
    assert len(stim_orders) > 4  # the order on a page is randomised too
    table = pd.read_csv(s / "private" / "stimuli.csv")
    v = table.set_index("system")["arm_angular_velocity"]
    assert table.loc[table.system == "lively", "arm_angular_velocity"].mean() > \
        3 * table.loc[table.system == "calm", "arm_angular_velocity"].mean()


def test_stimuli_share_one_figure_and_length(parallel_study):
    import cv2

    s = parallel_study
    key = json.loads((s / "private" / "key.json").read_text())
    item = key["items"][0]["id"]
    counts, shapes = set(), set()
    for sid, st in key["stimuli"].items():
        if st["item"] != item:
            continue
        cap = cv2.VideoCapture(str(s / "media" / f"{sid}.mp4"))
        counts.add(int(cap.get(cv2.CAP_PROP_FRAME_COUNT)))
        ok, frame = cap.read()
        assert ok
        shapes.add(frame.shape)
        cap.release()
    assert len(counts) == 1 and len(shapes) == 1 and shapes.pop() == (48, 48, 3)


def test_simulate_import_analyze(parallel_study, capsys):
    s = parallel_study
    run(["study", "simulate", f"study={s}", TRUTH, "raters=30", "inattentive=0.2", "low_approval=0.1"])
    results = s / "results.csv"
    assert results.is_file()
    population = json.loads((s / "results.csv.truth.json").read_text())["workers"]
    run(["study", "import", f"study={s}"])
    imp = s / "imported"
    workers = pd.read_parquet(imp / "workers.parquet").set_index("worker")
    excluded = set(workers.index[workers["filtered"]])
    inattentive = {w for w, p in population.items() if not p["attentive"]}
    low = {w for w, p in population.items() if p["low_approval"]}
    assert inattentive <= excluded and low <= excluded  # every bad rater is caught
    assert len(excluded - inattentive - low) <= 2  # and few good ones
    report = (imp / "report.md").read_text()
    for w in excluded:
        assert w in report  # every exclusion is listed with its reason
    assert "Filtered workers" in report and "Failed checks" in report
    ratings = pd.read_parquet(imp / "ratings.parquet")
    assert set(ratings["system"]) == {"ground_truth", "lively", "calm"}
    capsys.readouterr()
    run(["study", "analyze", f"study={s}"])
    out = capsys.readouterr().out.strip().splitlines()
    assert out[-1] == "ranking: ground_truth > lively > calm"
    a = s / "analysis"
    for f in ("report.md", "boxplot.png", "significance.png", "velocity.png", "results.json"):
        assert (a / f).stat().st_size > 0
    res = json.loads((a / "results.json").read_text())
    assert all(t["significant"] for t in res["tests"])
    assert (a / "report.md").read_text().strip().splitlines()[-1] == out[-1]
    assert "pearson_r" in res["velocity"]


def test_pairwise_study(study_inputs, tmp_path, capsys):
    out = tmp_path / "pw"
    run(export_args(study_inputs, out, design="pairwise", extra=["question=appropriateness"], segments=2))
    key = json.loads((out / "private" / "key.json").read_text())
    kinds = [p["kind"] for p in key["pages"].values()]
    assert kinds.count("pair") == 2 * 3 and kinds.count("check") == 2
    assert all(len(p["stimuli"]) == 2 for p in key["pages"].values())
    run(["study", "simulate", f"study={out}", "truth={ground_truth: 80, lively: 50, calm: 20}", "raters=30"])
    run(["study", "import", f"study={out}"])
    capsys.readouterr()
    run(["study", "analyze", f"study={out}"])
    assert capsys.readouterr().out.strip().splitlines()[-1] == "ranking: ground_truth > lively > calm"
    report = (out / "analysis" / "report.md").read_text()
    assert "binomial" in report and "no preference" in report
    # the answers as the leaderboard's votes: Elo with rater-bootstrap intervals, in the truth's order
    elo = json.loads((out / "analysis" / "elo.json").read_text())
    assert elo["ground_truth"]["elo"] > elo["lively"]["elo"] > elo["calm"]["elo"]
    assert all(v["ci95"][0] <= v["elo"] <= v["ci95"][1] for v in elo.values())
    assert "Elo (Bradley-Terry" in report and (out / "analysis" / "elo.png").is_file()


def test_import_flags_broken_answers(parallel_study, tmp_path):
    from evaluation.study.results import import_study
    from evaluation.study.stage import read_key
    from annotation.workers import FilterParams

    key = read_key(parallel_study)
    rows = list(csv.DictReader(open(parallel_study / "results.csv")))
    header = list(rows[0].keys())
    broken = [dict(rows[0]), dict(rows[1]), dict(rows[2])]
    broken[0]["Answer.ratings"] = "{not json"
    ans = json.loads(broken[1]["Answer.ratings"])
    page = next(iter(ans["pages"]))
    ans["pages"][page][next(iter(ans["pages"][page]))] = 140
    broken[1]["Answer.ratings"] = json.dumps(ans)
    ans = json.loads(broken[2]["Answer.ratings"])
    del ans["pages"][page]
    broken[2]["Answer.ratings"] = json.dumps(ans)
    f = tmp_path / "r.csv"
    with open(f, "w", newline="") as fh:
        w = csv.DictWriter(fh, header)
        w.writeheader()
        w.writerows(broken)
    ratings, checks, workers, report, counts = import_study(f, key, FilterParams(min_approved=0, min_approval_rate=0))
    assert counts["filtered_assignments"] == 3
    assert "unreadable JSON" in report and "outside 0-100" in report and "pages unanswered" in report


def test_one_line_errors(parallel_study, tmp_path, capsys, study_inputs):
    err = _cli_error(capsys, ["study", "simulate", f"study={parallel_study}", "truth={ground_truth: 70}",
                              f"out={tmp_path / 'x.csv'}"])
    assert "truth must give exactly the study's systems" in err and "missing" in err
    err = _cli_error(capsys, ["study", "export", "systems=[ground_truth,nonsense]", f"out={tmp_path / 's'}",
                              f"corpus={study_inputs['corpus']}"])
    assert "unknown system 'nonsense'" in err
    bad = tmp_path / "bad.csv"
    bad.write_text("a,b\n1,2\n")
    err = _cli_error(capsys, ["study", "import", f"study={parallel_study}", f"results={bad}",
                              f"out={tmp_path / 'imp'}"])
    assert str(bad) in err and "WorkerId" in err
    err = _cli_error(capsys, ["study", "analyze", f"study={tmp_path}", f"out={tmp_path / 'an'}"])
    assert str(tmp_path) in err
    # the ratings of one study analysed against another study's key
    other = tmp_path / "other"
    run(export_args(study_inputs, other, extra=["attention.given=0", "attention.mismatch=0"], segments=2))
    run(["study", "simulate", f"study={parallel_study}", TRUTH, "raters=6", f"out={tmp_path / 'r.csv'}"])
    run(["study", "import", f"study={parallel_study}", f"results={tmp_path / 'r.csv'}", f"out={tmp_path / 'imp'}"])
    err = _cli_error(capsys, ["study", "analyze", f"study={other}", f"imported={tmp_path / 'imp'}",
                              f"out={tmp_path / 'an2'}"])
    assert "not in the key" in err and "imported" in err


def test_design_checks_and_sessions():
    items = [{"id": f"i{k}", "text": "t", "duration": 3.0} for k in range(5)]
    key = build_design("parallel", "human_likeness", "q", items, ["a", "b", "c"], CheckParams(mismatch=2, given=2),
                       sessions=6, seed=3)
    mis = [s for s in key["stimuli"].values() if s["kind"] == "mismatch"]
    assert len(mis) == 2 and all(s["source_item"] != s["item"] for s in mis)
    given = [s for s in key["stimuli"].values() if s["kind"] == "given"]
    assert len(given) == 2 and all(10 <= s["expected"] <= 90 and str(s["expected"]) in s["overlay"] for s in given)
    for p in key["pages"].values():
        for c in p["checks"]:
            assert c["stimulus"] in p["stimuli"]
            if c["kind"] == "mismatch":
                assert c["reference"] in p["stimuli"] and key["stimuli"][c["reference"]]["system"] == "a"
    again = build_design("parallel", "human_likeness", "q", items, ["a", "b", "c"], CheckParams(mismatch=2, given=2),
                         sessions=6, seed=3)
    assert again == key  # seeded
    assert len(set(key["stimuli"])) == len(key["stimuli"]) and all(re.fullmatch(r"s[0-9a-f]{10}", s)
                                                                  for s in key["stimuli"])


def test_texts_with_generate_folders(tmp_path, capsys):
    """texts= are spoken by the TTS; systems from folders of `tgt generate` outputs named by item (text00, ...)."""
    from .conftest import FPS, lifelike

    for name, amp in (("a", 0.2), ("b", 0.05)):
        for k in range(2):
            d = tmp_path / name / f"text{k:02d}"
            d.mkdir(parents=True)
            np.savez(d / "motion.npz", positions=lifelike(40, amp, 1.0, k), fps=np.array(FPS))
    out = tmp_path / "st"
    run(["study", "export", "texts=[we built a wall,so small]", f"systems=[a:{tmp_path / 'a'},{tmp_path / 'b'}]",
         "size=32", "sessions=2", f"out={out}", f"work={tmp_path}"])
    key = json.loads((out / "private" / "key.json").read_text())
    assert [it["id"] for it in key["items"]] == ["text00", "text01"] and key["systems"] == ["a", "b"]
    assert all(it["duration"] > 0.3 for it in key["items"])
    err = _cli_error(capsys, ["study", "export", "texts=[hello there]", f"systems=[ground_truth,a:{tmp_path / 'a'}]",
                              f"out={tmp_path / 'st2'}", "attention.mismatch=0"])
    assert "ground_truth needs corpus segments" in err
    assert not (tmp_path / "st2").exists()  # nothing half-written


def test_velocity_relation_is_found_when_ratings_follow_it(parallel_study, tmp_path):
    """With ratings that rise with the arm angular velocity, the analysis finds the positive correlation."""
    s = parallel_study
    res = tmp_path / "vel.csv"
    run(["study", "simulate", f"study={s}", "truth={ground_truth: 50, lively: 50, calm: 50}", "raters=20",
         "velocity_slope=40", "inattentive=0", "low_approval=0", f"out={res}"])
    run(["study", "import", f"study={s}", f"results={res}", f"out={tmp_path / 'imp'}"])
    run(["study", "analyze", f"study={s}", f"imported={tmp_path / 'imp'}", f"out={tmp_path / 'an'}"])
    vel = json.loads((tmp_path / "an" / "results.json").read_text())["velocity"]
    assert vel["spearman_rho"] > 0.6 and vel["spearman_p"] < 0.01


def test_pairwise_pairs_option():
    items = [{"id": f"i{k}", "text": "t", "duration": 2.0} for k in range(3)]
    key = build_design("pairwise", "human_likeness", "q", items, ["gt", "ours", "robot"], CheckParams(),
                       sessions=2, seed=0, pairs=[["robot", "ours"], ["gt", "robot"]])
    got = {tuple(p["pair"]) for p in key["pages"].values() if p["kind"] == "pair"}
    assert got == {("ours", "robot"), ("gt", "robot")}
    from tgt_dataset.errors import TgtError
    with pytest.raises(TgtError, match="two different systems"):
        build_design("pairwise", "human_likeness", "q", items, ["gt", "ours"], CheckParams(), 1, 0,
                     pairs=[["gt", "gt"]])
