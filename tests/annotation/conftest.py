"""Fixtures: a small corpus with known gestures and an MTurk results file of a simulated crowd on it,
written with the quirks of real downloads (short rows, MTurk dates, `100% (n/n)` rates)."""

from __future__ import annotations

import csv
import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from annotation.hit import transcript_json
from annotation.simulate import random_confusions, true_gestures, worker_spans
from tgt_dataset.artifacts import artifact_writer
from tgt_dataset.corpus import CorpusData, write_corpus
from tgt_dataset.records import GestureAnnotation, PoseSequence, Segment, WordTiming

ROOT = Path(__file__).resolve().parents[2]
REALDATA = ROOT.parent / "shared" / "realdata"
MTURK = REALDATA / "mturk"

VOCAB = ("we built a really big wall around the city and then it fell down so people "
         "came from far away to see the round tower that was left standing there").split()
HEADER = ["HITId", "HITTypeId", "Title", "Description", "Keywords", "Reward", "CreationTime", "MaxAssignments",
          "RequesterAnnotation", "AssignmentDurationInSeconds", "AutoApprovalDelayInSeconds", "Expiration",
          "NumberOfSimilarHITs", "LifetimeInSeconds", "AssignmentId", "WorkerId", "AssignmentStatus", "AcceptTime",
          "SubmitTime", "AutoApprovalTime", "ApprovalTime", "RejectionTime", "RequesterFeedback",
          "WorkTimeInSeconds", "LifetimeApprovalRate", "Last30DaysApprovalRate", "Last7DaysApprovalRate",
          "Input.clip_id", "Input.video_url", "Input.audio_url", "Input.duration", "Input.transcript",
          "Answer.annotation", "Approve", "Reject"]


@dataclass
class Crowd:
    corpus: Path
    results: Path
    gold: Path
    truth: pd.DataFrame  # clip, start, end, type (clip-relative seconds)
    word_truth: pd.DataFrame  # clip, index, type
    confusion: np.ndarray  # (W, 3, 3)
    workers: list[str]
    spammers: list[str]
    new_worker: str
    low_rate_worker: str


def mturk_date(t: pd.Timestamp) -> str:
    local = t - pd.Timedelta(hours=7)
    return local.strftime("%a %b %d %H:%M:%S PDT %Y")


def make_crowd(root: Path, n_clips: int = 24, n_workers: int = 14, spammers: int = 3, seed: int = 0,
               jitter_s: float = 0.12) -> Crowd:
    rng = np.random.default_rng(seed)
    segs, poses, gestures, truth_rows, word_rows = [], {}, [], [], []
    for c in range(n_clips):
        vid = f"talk{c // 6}"
        start = 30.0 + 20.0 * (c % 6)  # clips sit inside a longer video: clip times differ from video times
        dur = float(rng.uniform(7.0, 11.0))
        n_words = int(dur * 2.2)
        edges = np.sort(rng.uniform(0.1, dur - 0.1, size=2 * n_words))
        words = tuple(WordTiming(str(VOCAB[(c * 7 + k) % len(VOCAB)]), start + edges[2 * k], start + edges[2 * k + 1])
                      for k in range(n_words))
        sid = f"{vid}_{c % 6:03d}"
        segs.append(Segment(sid, vid, f"spk{c // 6}", start, start + dur, words, "train"))
        t = int(round(dur * 25))
        px = rng.uniform(200, 900, (t, 25, 2)).astype(np.float32)
        px[:, 10:15] = np.nan  # legs out of frame, as in TED
        poses[sid] = {"3d": PoseSequence(rng.normal(0, 0.05, (t, 13, 3)).astype(np.float32), 25.0, "canonical",
                                         "root_rel_m", start=start),
                      "2d": PoseSequence(px, 25.0, "openpose_body25", "image_px", start=start,
                                         confidence=np.full((t, 25), 0.9, np.float32))}
        tg = true_gestures(dur, rng)
        for k, g in enumerate(tg):
            wt = [w.text for w in words if g.start <= 0.5 * (w.start + w.end) - start < g.end][:1]
            gestures.append(GestureAnnotation(sid, start + g.start, start + g.end, g.type,
                                              words=tuple(wt) if g.type == "Imagistic" else (), id=f"{sid}_{k}",
                                              source="ground_truth"))
            truth_rows.append({"clip": sid, "start": g.start, "end": g.end, "type": g.type})
        for k, w in enumerate(words):
            mid = 0.5 * (w.start + w.end) - start
            typ = next((g.type for g in tg if g.start <= mid < g.end), "")
            word_rows.append({"clip": sid, "index": k, "type": typ})
    corpus = root / "corpus"
    with artifact_writer(corpus, "test") as w:
        write_corpus(w, CorpusData(segs, poses, gestures))

    conf = random_confusions(n_workers, 3, rng, accuracy=(0.65, 0.95))
    names = [f"W{j:03d}" for j in range(n_workers)]
    spam_idx = list(range(n_workers - spammers, n_workers))
    conf[spam_idx] = 1.0 / 3
    new_worker, low_rate = names[0], names[1]
    rates = {w: "100% (250/250)" for w in names}
    rates[new_worker] = "100% (20/20)"
    rates[low_rate] = "80% (400/500)"
    truth = pd.DataFrame(truth_rows)
    seg_by_id = {s.id: s for s in segs}
    rows = []
    attention = {"attn_000": segs[0].id, "attn_001": segs[1].id}
    gold = {a: [{"start": r.start, "end": r.end, "type": r.type, "words": []}
                for r in truth[truth["clip"] == sid].itertuples()] for a, sid in attention.items()}
    clip_list = [s.id for s in segs] + list(attention)
    t0 = pd.Timestamp("2021-03-15 20:00:00", tz="UTC")
    n_assign = 0
    for h, clip in enumerate(clip_list):
        sid = attention.get(clip, clip)
        seg = seg_by_id[sid]
        wt = np.array([[w.start - seg.start, w.end - seg.start] for w in seg.words])
        tg = [g for g in true_gestures_of(truth, sid)]
        chosen = rng.choice(n_workers, size=n_workers if clip in attention else int(rng.integers(3, 6)), replace=False)
        for j in chosen:
            if j in spam_idx:  # spammers: random boundaries and types
                cuts = np.sort(rng.uniform(0, seg.duration, 4))
                spans = [{"start": round(float(a), 3), "end": round(float(b), 3), "type": str(rng.choice(["Beat", "Imagistic", "No-Gesture"])),
                          "words": []} for a, b in zip(cuts[:-1], cuts[1:])]
            else:
                spans = [{"start": round(s.start, 3), "end": round(s.end, 3), "type": s.type, "words": list(s.words)}
                         for s in worker_spans(tg, conf[j], rng, jitter_s, duration=seg.duration, word_times=wt)]
            for s in spans:
                if s["type"] == "Imagistic" and not s["words"] and len(wt):
                    s["words"] = [int(np.argmin(np.abs(wt.mean(axis=1) - 0.5 * (s["start"] + s["end"]))))]
            accept = t0 + pd.Timedelta(minutes=3 * n_assign)
            work = int(seg.duration * 4 + rng.integers(5, 60)) if j not in spam_idx else 4
            n_assign += 1
            row = [f"HIT{h:04d}", "TYPE1", "Mark gestures", "desc", "gesture", "$0.25", mturk_date(t0), "5",
                   "BatchId:1;", "3600", "259200", mturk_date(t0 + pd.Timedelta(days=7)), "", "",
                   f"A{n_assign:05d}", names[j], "Rejected" if (j in spam_idx and rng.random() < 0.3) else "Submitted",
                   mturk_date(accept), mturk_date(accept + pd.Timedelta(seconds=work)), "", "", "", "",
                   str(work), rates[names[j]], rates[names[j]], rates[names[j]],
                   clip, f"media/{sid}.mp4", f"media/{sid}.wav", f"{seg.duration:.3f}",
                   transcript_json([(w.text, w.start - seg.start, w.end - seg.start) for w in seg.words]),
                   json.dumps({"spans": spans, "comment": ""})]
            rows.append(row)  # Approve / Reject cells missing, as in real downloads
    results = root / "mturk" / "batch_results.csv"
    results.parent.mkdir(parents=True)
    with open(results, "w", newline="") as f:
        wr = csv.writer(f, quoting=csv.QUOTE_ALL)
        wr.writerow(HEADER)
        wr.writerows(rows)
    gold_path = root / "mturk" / "attention_gold.json"
    gold_path.write_text(json.dumps(gold))
    return Crowd(corpus, results, gold_path, truth, pd.DataFrame(word_rows), conf, names,
                 [names[j] for j in spam_idx], new_worker, low_rate)


def true_gestures_of(truth: pd.DataFrame, sid: str):
    from annotation.spans import Span

    return [Span(r.start, r.end, r.type) for r in truth[truth["clip"] == sid].itertuples()]


@pytest.fixture(scope="session")
def crowd(tmp_path_factory) -> Crowd:
    return make_crowd(tmp_path_factory.mktemp("crowd"))


@pytest.fixture(scope="session")
def imported(crowd, tmp_path_factory) -> Path:
    """The crowd's results imported with the default filters."""
    from tgt_dataset.cli import run

    out = tmp_path_factory.mktemp("imp") / "annotations"
    run(["annotate", "import", f"results={crowd.results}", f"out={out}"])
    return out


@pytest.fixture
def mturk_dir() -> Path:
    if not MTURK.is_dir():
        pytest.skip(f"../shared/realdata/mturk is absent ({MTURK}): real MTurk batch tests need it")
    return MTURK
