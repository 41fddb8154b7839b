"""The results reader: each quirk of real MTurk downloads, on hand-made files and on the shared real ones."""

from __future__ import annotations

import math

import numpy as np
import pandas as pd
import pytest

from annotation.mturk import (assignments, categorical_answers, parse_bool, parse_rate, parse_status, parse_time,
                              read_batch)
from tgt_dataset.errors import InputError, TgtError

HEAD = "HITId,AssignmentId,WorkerId,AssignmentStatus,AcceptTime,SubmitTime,WorkTimeInSeconds,LifetimeApprovalRate,Input.x,Answer.a,Approve,Reject\n"


def test_parse_rate():
    assert parse_rate("100% (20/20)") == (1.0, 20.0, 20.0)
    assert parse_rate(" 95% (19/20) ") == (0.95, 19.0, 20.0)
    r = parse_rate("98%")
    assert r[0] == 0.98 and math.isnan(r[1])
    r = parse_rate("0% (0/0)")  # no history: the rate is undefined, not zero
    assert math.isnan(r[0]) and r[1:] == (0.0, 0.0)
    assert all(math.isnan(x) for x in parse_rate(""))
    assert all(math.isnan(x) for x in parse_rate("n/a"))


def test_parse_time_zones_and_iso():
    assert parse_time("Mon Mar 15 23:03:02 PDT 2021") == pd.Timestamp("2021-03-16 06:03:02", tz="UTC")
    assert parse_time("Mon Mar 01 20:48:54 PST 2021") == pd.Timestamp("2021-03-02 04:48:54", tz="UTC")
    assert parse_time("Thu Dec 21 20:32:50 UTC 2023") == pd.Timestamp("2023-12-21 20:32:50", tz="UTC")
    assert parse_time("2021-03-15T23:03:02Z") == pd.Timestamp("2021-03-15 23:03:02", tz="UTC")
    assert parse_time("") is pd.NaT and parse_time("nan") is pd.NaT and parse_time("garbage") is pd.NaT


def test_parse_status_and_bool():
    assert parse_status("approved") == "Approved" and parse_status(" Rejected") == "Rejected"
    assert parse_status("") == "Submitted" and parse_status("Weird") == "Weird"
    assert parse_bool("True") is True and parse_bool("false") is False and parse_bool("") is False
    assert parse_bool("maybe") is None


def test_short_rows_are_padded_and_dates_parsed(tmp_path):
    p = tmp_path / "b.csv"
    p.write_text(HEAD + '"H1","A1","W1","Approved","Mon Mar 15 23:03:02 PDT 2021","Mon Mar 15 23:05:02 PDT 2021",'
                 '"120","100% (20/20)","x1","yes"\n'
                 '"H1","A2","W2","Rejected","","","","","x1","no","",""\n')
    b = read_batch(p)
    assert b.short_rows == 1 and len(b.table) == 2
    a = assignments(b)
    assert list(a["assignment"]) == ["A1", "A2"]
    assert a["work_time_s"].iloc[0] == 120.0
    assert a["status"].tolist() == ["Approved", "Rejected"]
    assert a["approved"].iloc[0] == 20 and math.isnan(a["approved"].iloc[1])
    assert (a["submit_time"].iloc[0] - a["accept_time"].iloc[0]).total_seconds() == 120


def test_work_time_falls_back_to_submit_minus_accept(tmp_path):
    p = tmp_path / "b.csv"
    p.write_text(HEAD + 'H1,A1,W1,Submitted,Mon Mar 15 23:03:02 PDT 2021,Mon Mar 15 23:04:32 PDT 2021,,,x,y,,\n')
    assert assignments(read_batch(p))["work_time_s"].iloc[0] == 90.0


def test_pandas_index_column_bom_quoted_newlines_and_duplicates(tmp_path):
    p = tmp_path / "b.csv"
    text = ("," + HEAD.replace(",Approve,Reject", "") +
            '0,H1,A1,W1,Submitted,,,10,,x,"line one\nline two"\n'
            '1,H1,A1,W1,Submitted,,,10,,x,"again"\n')
    p.write_bytes(b"\xef\xbb\xbf" + text.encode())
    b = read_batch(p)
    assert b.index_column and "HITId" in b.table.columns
    assert b.table["Answer.a"].iloc[0] == "line one\nline two"
    assert b.lines == [2, 4]  # the first row spans two lines
    a = assignments(b)
    assert len(a) == 2  # a repeated assignment id is kept (and logged), never dropped


def test_refuses_unknown_layouts(tmp_path):
    p = tmp_path / "b.csv"
    p.write_text("a,b\n1,2\n")
    with pytest.raises(InputError, match="WorkerId"):
        read_batch(p)
    p.write_text(HEAD + "H,A,W,Submitted,,,,,x,y,,,EXTRA\n")
    with pytest.raises(InputError, match="extra cells"):
        read_batch(p)
    with pytest.raises(InputError, match="missing"):
        read_batch(tmp_path / "nope.csv")


def test_categorical_column_and_crowd_form_booleans(tmp_path):
    p = tmp_path / "b.csv"
    p.write_text("HITId,AssignmentId,WorkerId,Answer.q_1.option_1,Answer.q_1.option_2,Answer.q_1.option_3,Answer.c\n"
                 "H,A1,W1,False,True,False,cat\n"
                 "H,A2,W2,False,False,False,\n"
                 "H,A3,W3,True,False,True,dog\n")
    b = read_batch(p)
    labels, bad = categorical_answers(b, "Answer.q_1")
    assert labels.tolist() == ["option_2", "", ""] and bad == {"blank": 1, "ambiguous": 1}
    labels, bad = categorical_answers(b, "c")
    assert labels.tolist() == ["cat", "", "dog"] and bad["blank"] == 1
    with pytest.raises(TgtError, match="no answer column"):
        categorical_answers(b, "q_9")


@pytest.mark.realdata
def test_real_facial_expression_batch_keeps_every_assignment(mturk_dir):
    p = mturk_dir / "FacialExpression_Batch_4350992_batch_results.csv"
    b = read_batch(p)
    a = assignments(b)
    expected = len(pd.read_csv(p))  # an independent count of data rows
    assert len(a) == expected == 2100
    assert b.short_rows == expected  # every data row lacks Approve/Reject
    assert a["assignment"].is_unique and a["accept_time"].notna().all()
    assert (a["submit_time"] >= a["accept_time"]).all()
    assert set(a["status"]) == {"Submitted"}
    assert a["approval_total"].notna().all()
    labels, bad = categorical_answers(b, "category.label")
    assert bad == {"blank": 0, "ambiguous": 0}
    assert set(labels) == {"surprise", "fear", "disgust", "happy", "sad", "neutral", "angry"}


@pytest.mark.realdata
def test_real_pandas_resaved_batch(mturk_dir):
    p = mturk_dir / "transparentCIS_pilot_qs3_output.csv"
    b = read_batch(p)
    assert b.index_column and len(b.table.columns) == 724
    a = assignments(b)
    assert len(a) == len(pd.read_csv(p)) == 5
    assert set(a["status"]) == {"Approved"}
    assert np.isfinite(a["work_time_s"]).all()
    labels, bad = categorical_answers(b, "Answer.coherence_1")
    assert all(lab.startswith("option_") for lab in labels) and bad["ambiguous"] == 0


def test_tab_separated_resave(tmp_path):
    p = tmp_path / "b.tsv"
    p.write_text(HEAD.replace(",", "\t") + "H1\tA1\tW1\tApproved\t\t\t30\t99% (99/100)\tx\ty\t\t\n")
    a = assignments(read_batch(p))
    assert a["worker"].tolist() == ["W1"] and a["approved"].iloc[0] == 99


# -- hostile input (issue 14: bounded resources, cut files, escaped reports) --------------------------------
def test_nul_file_is_refused_from_its_first_kb_with_a_short_message(tmp_path):
    import tracemalloc

    p = tmp_path / "nul.csv"
    with open(p, "wb") as f:
        f.truncate(50 * 2**20)  # 50 MB of NUL bytes (sparse: no disk used)
    tracemalloc.start()
    try:
        with pytest.raises(InputError) as e:
            read_batch(p)
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    msg = str(e.value)
    assert str(p) in msg and "binary" in msg and len(msg) < 200 + len(str(p))
    assert "\x00" not in msg and "\n" not in msg
    assert peak < 5 * 2**20  # the file is not read: 50 MB would be


def test_header_must_be_the_first_line(tmp_path):
    p = tmp_path / "b.csv"
    p.write_text("exported from the requester site\n" + HEAD + "H1,A1,W1,Submitted,,,,,x,y,,\n")
    with pytest.raises(InputError, match="first line") as e:
        read_batch(p)
    assert "exported from" in str(e.value)
    p.write_text("x" * 5000 + "\n")  # a long first line is quoted in part only
    with pytest.raises(InputError) as e:
        read_batch(p)
    assert len(str(e.value)) < 300 + len(str(p))


def test_huge_cells_are_quoted_in_part_only(tmp_path):
    p = tmp_path / "b.csv"
    p.write_text(HEAD + "H,A,W,Submitted,,,,,x,y,,," + "E" * 100_000 + "\n")
    with pytest.raises(InputError, match="extra cells") as e:
        read_batch(p)
    assert len(str(e.value)) < 400 + len(str(p))


def test_a_file_cut_inside_a_quoted_cell_is_reported(tmp_path, caplog):
    p = tmp_path / "b.csv"
    p.write_text(HEAD + 'H1,A1,W1,Submitted,,,30,,x,"[{""start"": 1}]",,\n'
                        'H1,A2,W2,Submitted,,,30,,x,"[{""start"": 1, ""en')
    with caplog.at_level("WARNING"):
        b = read_batch(p)
    assert len(b.table) == 2  # nothing dropped
    assert b.truncated == 3  # the line the cut row starts on
    warn = [r.getMessage() for r in caplog.records if r.levelname == "WARNING"]
    assert any(str(p) in w and "line 3" in w and "cut" in w for w in warn)


def test_a_last_row_shorter_than_every_other_is_reported(tmp_path, caplog):
    p = tmp_path / "b.csv"
    p.write_text(HEAD + "H1,A1,W1,Submitted,,,30,,x,y\nH1,A2,W2,Submitted,,,30,,x,y\nH1,A3,W3,Subm")
    with caplog.at_level("WARNING"):
        b = read_batch(p)
    assert b.truncated == 4 and len(b.table) == 3
    assert any("line 4" in r.getMessage() and "cut" in r.getMessage() for r in caplog.records)


def test_short_rows_of_a_whole_file_are_not_a_cut(tmp_path, caplog):
    p = tmp_path / "b.csv"
    p.write_text(HEAD + "H1,A1,W1,Submitted,,,30,,x,y\nH1,A2,W2,Submitted,,,30,,x,y\n")
    with caplog.at_level("WARNING"):
        b = read_batch(p)
    assert b.truncated is None and not [r for r in caplog.records if r.levelname == "WARNING"]


def test_import_report_escapes_worker_ids(tmp_path):
    from annotation.judgements import import_results
    from annotation.workers import FilterParams

    p = tmp_path / "b.csv"
    evil = "<script>alert(1)</script>|x"
    p.write_text("HITId,AssignmentId,WorkerId,AssignmentStatus,WorkTimeInSeconds,LifetimeApprovalRate,"
                 "Input.clip_id,Answer.annotation\n"
                 f'H1,A1,"{evil}",Rejected,30,10% (1/10),c1,"[]"\n'
                 f'H1,A2,W2,Submitted,30,100% (200/200),c1,"[]"\n')
    _, _, report, _ = import_results(p, None, FilterParams())
    assert "<script>" not in report and "&lt;script&gt;" in report
    row = next(ln for ln in report.splitlines() if "alert" in ln)
    assert row.count("|") - row.count("\\|") == 7  # the cell's `|` does not add a column


def test_docs_give_the_import_attention_default_of_the_config():
    import re
    from pathlib import Path

    import yaml

    root = Path(__file__).resolve().parents[2]
    cfg = yaml.safe_load((root / "configs" / "annotate_import.yaml").read_text())["filters"]
    doc = (root / "docs" / "annotation.md").read_text()
    row = next(ln for ln in doc.splitlines() if "attention_min_agreement" in ln and ln.startswith("|"))
    default = row.split("|")[2]
    assert re.search(rf"\b{cfg['attention_min_agreement']}\b", default), row
    assert cfg["attention_rule"] in row


def test_import_report_notes_a_cut_last_row(tmp_path):
    from annotation.judgements import import_results
    from annotation.workers import FilterParams

    p = tmp_path / "b.csv"
    p.write_text("HITId,AssignmentId,WorkerId,AssignmentStatus,WorkTimeInSeconds,Input.clip_id,Answer.annotation\n"
                 'H1,A1,W1,Submitted,30,c1,"[]"\nH1,A2,W2,Submitted,30,c1,"[{""start')
    _, _, report, s = import_results(p, None, FilterParams())
    assert s["assignments"] == 2
    assert "cut" in report and "line 3" in report


def test_attention_gold_that_is_binary_is_refused_unread(tmp_path):
    from annotation.judgements import read_attention_gold

    p = tmp_path / "attention_gold.json"
    with open(p, "wb") as f:
        f.truncate(30 * 2**20)
    with pytest.raises(InputError, match="attention_gold.json: binary data") as e:
        read_attention_gold(p)
    assert len(str(e.value)) < 200 + len(str(p))


def test_a_good_start_then_100_mb_of_nul_bytes_is_refused_with_bounded_memory(tmp_path):
    import tracemalloc

    p = tmp_path / "b.csv"
    with open(p, "wb") as f:
        f.write((HEAD + "H1,A1,W1,Submitted,,,30,,x,y\n" * 60).encode())  # past the 1 KB sniff
        f.truncate(100 * 2**20)  # then 100 MB of NUL bytes without a line end (sparse)
    tracemalloc.start()
    try:
        with pytest.raises(InputError, match="longer than") as e:
            read_batch(p)
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    assert "line 62" in str(e.value) and len(str(e.value)) < 200 + len(str(p))
    assert peak < 60 * 2**20, f"{peak / 2**20:.0f} MB"
