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
