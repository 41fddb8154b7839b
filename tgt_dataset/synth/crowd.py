"""A simulated MTurk crowd labelling the clips with our HIT (docs/formats/mturk-hit.md): workers with their own
confusion between the three types, boundary noise, merged and skipped spans, a few spammers, attention-check
clips, approved / rejected / pending assignments; written as a raw requester batch-results CSV with the real
files' quirks (algorithms.md §1.6)."""

from __future__ import annotations

import csv
import io
import json
import math
from dataclasses import dataclass

import numpy as np

from ..records import GESTURE_TYPES
from .config import CrowdConfig
from .rng import stream, token

UPPER = "0123456789ABCDEFGHIJKLMNOPQRSTUVWXYZ"
TITLE = "Label the gestures of a speaker in a short TED talk clip"
DESCRIPTION = "Watch a 10-second clip, mark each gesture's span and choose Beat, Imagistic or No-Gesture"
KEYWORDS = "video, gesture, annotation, speech"
INPUT_COLUMNS = ("clip_id", "video_url", "audio_url", "duration", "transcript")
HEADER = ("HITId", "HITTypeId", "Title", "Description", "Keywords", "Reward", "CreationTime", "MaxAssignments",
          "RequesterAnnotation", "AssignmentDurationInSeconds", "AutoApprovalDelayInSeconds", "Expiration",
          "NumberOfSimilarHITs", "LifetimeInSeconds", "AssignmentId", "WorkerId", "AssignmentStatus", "AcceptTime",
          "SubmitTime", "AutoApprovalTime", "ApprovalTime", "RejectionTime", "RequesterFeedback",
          "WorkTimeInSeconds", "LifetimeApprovalRate", "Last30DaysApprovalRate", "Last7DaysApprovalRate") \
    + tuple(f"Input.{c}" for c in INPUT_COLUMNS) + ("Answer.annotation", "Approve", "Reject")
ATTENTION_MIN_AGREEMENT = 0.6
_T = {t: i for i, t in enumerate(GESTURE_TYPES)}


@dataclass
class Worker:
    id: str
    spammer: bool
    spam_style: str  # "" | "random" | "constant" | "lazy"
    constant_type: str
    confusion: np.ndarray  # (3, 3) rows: true type, columns: answered type (GESTURE_TYPES order)
    boundary_sigma: float
    p_merge: float
    p_skip: float
    word_recall: float
    activity: float
    history_total: int
    history_approved: int
    last30: tuple[int, int]
    last7: tuple[int, int]

    def to_json(self) -> dict:
        return {"spammer": self.spammer, "spam_style": self.spam_style, "constant_type": self.constant_type,
                "labels": list(GESTURE_TYPES), "confusion": np.round(self.confusion, 6).tolist(),
                "boundary_sigma_s": round(self.boundary_sigma, 6), "p_merge": round(self.p_merge, 6),
                "p_skip": round(self.p_skip, 6), "word_recall": round(self.word_recall, 6),
                "lifetime_approved": self.history_approved, "lifetime_total": self.history_total,
                "passes_history_filter": bool(self.history_approved > 100
                                              and self.history_approved > 0.9 * self.history_total)}


def _rate(approved: int, total: int) -> str:
    pct = 100 if total == 0 else math.floor(100 * approved / total)
    return f"{pct}% ({approved}/{total})"


def make_workers(seed: int, n: int, cfg: CrowdConfig) -> list[Worker]:
    roles = stream(seed, "crowd", "roles")
    order = roles.permutation(n)
    n_spam = max(1, int(round(cfg.spammer_frac * n))) if n >= 5 else 0
    n_new = int(round(cfg.new_worker_frac * n))
    n_low = int(round(cfg.low_rate_frac * n))
    a, b, c = n_spam, n_spam + n_new, n_spam + n_new + n_low
    spam, new, low = set(order[:a]), set(order[a:b]), set(order[b:c])
    out = []
    for w in range(n):
        r = stream(seed, "crowd", "worker", w)
        wid = "A" + token(seed, "worker", w, length=int(r.integers(12, 14)), alphabet=UPPER)
        spammer = w in spam
        style, const = "", ""
        if spammer:
            style = ("random", "constant", "lazy")[int(r.integers(3))]
            const = GESTURE_TYPES[int(r.integers(3))] if style == "constant" else ("Beat" if style == "lazy" else "")
            if style == "random":
                conf = np.full((3, 3), 1.0 / 3.0)
            else:
                conf = np.zeros((3, 3))
                conf[:, _T[const]] = 1.0
        else:
            acc = r.uniform(*cfg.accuracy)
            conf = np.zeros((3, 3))
            for i in range(3):
                a = float(np.clip(acc + r.normal(0.0, 0.05), 0.4, 0.98))
                others = [j for j in range(3) if j != i]
                # Beat and No-Gesture are confused with each other more than with Imagistic
                bias = np.array([2.5 if {i, j} == {0, 2} else 1.0 for j in others])
                split = r.dirichlet(4.0 * bias / bias.sum() * 2)
                conf[i, i] = a
                conf[i, others] = (1 - a) * split
        total = int(r.integers(5, 96)) if w in new else int(np.exp(r.normal(np.log(900), 1.1))) + 101
        rate = r.uniform(0.78, 0.895) if w in low else r.uniform(0.95, 1.0)
        approved = int(math.floor(rate * total))
        t30 = min(total, int(r.integers(0, 60)) + 1)
        a30 = min(t30, int(round(t30 * min(1.0, rate + r.uniform(-0.02, 0.02)))))
        t7 = int(r.integers(0, t30 + 1))
        a7 = min(t7, int(round(t7 * rate)))
        out.append(Worker(wid, spammer, style, const, conf,
                          float(r.uniform(*cfg.boundary_sigma_s)) * (2.5 if spammer else 1.0),
                          float(np.clip(r.normal(cfg.p_merge, 0.05), 0, 0.5)),
                          float(np.clip(r.normal(cfg.p_skip, 0.03), 0, 0.3)), float(r.uniform(0.6, 0.97)),
                          float(np.clip(np.exp(r.normal(0.0, 0.8)), 0.3, 3.0)), total, approved, (a30, t30), (a7, t7)))
    return out


# ----------------------------------------------------------------------------- answers


def _r2(x: float) -> float:
    return round(float(x), 2)


def answer(clip: dict, worker: Worker, rng) -> dict:
    """A worker's answer to a clip, in the HIT's format: {"spans": [...], "comment": ""}."""
    dur = clip["duration"]
    n_words = len(clip["transcript"])
    if worker.spammer:
        if worker.spam_style == "random":
            k = int(rng.integers(1, 5))
            cuts = np.sort(rng.uniform(0, dur, k - 1))
            bounds = np.concatenate([[0.0], cuts, [dur]])
            spans = []
            for a, b in zip(bounds[:-1], bounds[1:]):
                t = GESTURE_TYPES[int(rng.integers(3))]
                words = [int(rng.integers(n_words))] if t == "Imagistic" and n_words else []
                spans.append({"start": _r2(a), "end": _r2(b), "type": t, "words": words})
        else:
            spans = [{"start": 0.0, "end": _r2(dur), "type": worker.constant_type, "words": []}]
        return {"spans": spans, "comment": ""}
    true = [dict(s) for s in clip["spans"]]
    merged = [true[0]]
    for s in true[1:]:  # merge some neighbours into one span
        if rng.random() < worker.p_merge:
            p = merged[-1]
            longer = p if p["end"] - p["start"] >= s["end"] - s["start"] else s
            merged[-1] = {"start": p["start"], "end": s["end"], "type": longer["type"],
                          "words": sorted(set(p["words"]) | set(s["words"]))}
        else:
            merged.append(s)
    bounds = [merged[0]["start"]] + [s["end"] for s in merged]
    sig = worker.boundary_sigma
    noisy = [min(dur, bounds[0] + abs(rng.normal(0, 0.5 * sig)))]
    for b in bounds[1:-1]:
        noisy.append(b + rng.normal(0, sig))
    noisy.append(max(0.0, bounds[-1] - abs(rng.normal(0, 0.5 * sig))))
    for i in range(1, len(noisy)):  # keep boundaries in order, spans at least 0.1 s
        noisy[i] = max(noisy[i], noisy[i - 1] + 0.1)
    noisy = [min(b, dur) for b in noisy]
    spans = []
    for s, a, b in zip(merged, noisy[:-1], noisy[1:]):
        if b - a < 0.05 or rng.random() < worker.p_skip:
            continue
        t = GESTURE_TYPES[int(rng.choice(3, p=worker.confusion[_T[s["type"]]]))]
        words: list[int] = []
        if t == "Imagistic":
            if s["type"] == "Imagistic" and s["words"] and rng.random() < worker.word_recall:
                words = list(s["words"])
            else:
                inside = [i for i, w in enumerate(clip["transcript"]) if a <= 0.5 * (w[1] + w[2]) < b]
                words = [int(rng.choice(inside))] if inside else []
        spans.append({"start": _r2(a), "end": _r2(b), "type": t, "words": words})
    return {"spans": spans, "comment": "nice task" if rng.random() < 0.01 else ""}


def agreement(answer_spans: list[dict], gold_spans: list[dict], step: float = 0.04) -> float:
    """Frame-level type agreement of an answer with gold spans over the gold-covered time (the HIT's
    attention-check rule)."""
    end = max([s["end"] for s in gold_spans] + [0.0])
    t = np.arange(0.0, end, step) + step / 2
    gold = np.full(len(t), -1)
    ans = np.full(len(t), -2)
    for s in gold_spans:
        gold[(t >= s["start"]) & (t < s["end"])] = _T[s["type"]]
    for s in answer_spans:
        ans[(t >= s["start"]) & (t < s["end"])] = _T[s["type"]]
    covered = gold >= 0
    return float((gold[covered] == ans[covered]).mean()) if covered.any() else 0.0


# ----------------------------------------------------------------------------- dates

_DAYS = ("Mon", "Tue", "Wed", "Thu", "Fri", "Sat", "Sun")
_MONTHS = ("Jan", "Feb", "Mar", "Apr", "May", "Jun", "Jul", "Aug", "Sep", "Oct", "Nov", "Dec")


def _days_from_civil(y: int, m: int, d: int) -> int:
    y -= m <= 2
    era = y // 400
    yoe = y - era * 400
    doy = (153 * (m + (-3 if m > 2 else 9)) + 2) // 5 + d - 1
    doe = yoe * 365 + yoe // 4 - yoe // 100 + doy
    return era * 146097 + doe - 719468


def _civil_from_days(z: int) -> tuple[int, int, int]:
    z += 719468
    era = z // 146097
    doe = z - era * 146097
    yoe = (doe - doe // 1460 + doe // 36524 - doe // 146096) // 365
    y = yoe + era * 400
    doy = doe - (365 * yoe + yoe // 4 - yoe // 100)
    mp = (5 * doy + 2) // 153
    d = doy - (153 * mp + 2) // 5 + 1
    m = mp + (3 if mp < 10 else -9)
    return y + (m <= 2), m, d


def _nth_sunday(y: int, m: int, n: int) -> int:
    first = _days_from_civil(y, m, 1)
    wd = (first + 3) % 7  # 0 = Monday (1970-01-01 was a Thursday)
    return first + (6 - wd) % 7 + 7 * (n - 1)


def mturk_date(utc_seconds: float) -> str:
    """`Mon Mar 15 23:03:02 PDT 2021`: US Pacific time as MTurk writes it (DST by the post-2007 US rule)."""
    s = int(utc_seconds)
    y = _civil_from_days(s // 86400)[0]
    dst_on = _nth_sunday(y, 3, 2) * 86400 + 10 * 3600  # 2:00 PST
    dst_off = _nth_sunday(y, 11, 1) * 86400 + 9 * 3600  # 2:00 PDT
    dst = dst_on <= s < dst_off
    local = s - (7 if dst else 8) * 3600
    days, rem = divmod(local, 86400)
    y, m, d = _civil_from_days(days)
    hh, rem = divmod(rem, 3600)
    mm, ss = divmod(rem, 60)
    return f"{_DAYS[(days + 3) % 7]} {_MONTHS[m - 1]} {d:02d} {hh:02d}:{mm:02d}:{ss:02d} {'PDT' if dst else 'PST'} {y}"


# ----------------------------------------------------------------------------- the batch


@dataclass
class Batch:
    input_csv: str
    results_csv: str
    workers: dict  # worker id -> truth
    attention_gold: dict  # attention clip id -> spans
    n_assignments: int


def _hit_inputs(clip: dict) -> list[str]:
    return [clip["clip_id"], clip["video_url"], clip["audio_url"], f"{clip['duration']:.3f}",
            json.dumps(clip["transcript"], separators=(",", ":"), ensure_ascii=False)]


def _max_type_share(spans: list[dict]) -> float:
    total = sum(s["end"] - s["start"] for s in spans) or 1.0
    return max(sum(s["end"] - s["start"] for s in spans if s["type"] == t) for t in GESTURE_TYPES) / total


def simulate_batch(clips: list[dict], seed: int, cfg: CrowdConfig) -> Batch:
    """clips: crowd_clip() dicts in corpus order. Deterministic for (clips, seed, cfg)."""
    n_workers = cfg.workers or max(12, int(math.ceil(len(clips) / 2.5)))
    workers = make_workers(seed, n_workers, cfg)
    r = stream(seed, "crowd", "batch")
    batch_id = cfg.batch_id or 4_000_000 + int(r.integers(0, 999_999))
    y, m, d = cfg.start_date
    t_create = _days_from_civil(y, m, d) * 86400 + 17 * 3600 + int(r.integers(0, 6 * 3600))  # ~9-15 h Pacific
    hit_type = token(seed, "hittype", length=30, alphabet=UPPER)

    # attention clips: copies of clips with an imagistic span where no type covers more than half the time,
    # so that answering one type everywhere fails the check
    n_attn = cfg.attention_clips or max(2, int(math.ceil(0.04 * len(clips))))
    good = [c for c in clips if len(c["spans"]) >= 3 and any(s["type"] == "Imagistic" for s in c["spans"])
            and _max_type_share(c["spans"]) <= 0.5]
    good = good or [c for c in clips if len(c["spans"]) >= 2] or clips
    src = [good[int(i)] for i in r.choice(len(good), size=min(n_attn, len(good)), replace=False)]
    attn = []
    for j, c in enumerate(src):
        a = dict(c)
        a["clip_id"] = f"attn_{j:03d}"
        attn.append(a)
    gold = {a["clip_id"]: [dict(s) for s in a["spans"]] for a in attn}

    weights = np.array([w.activity for w in workers])
    jobs: dict[int, list[int]] = {}  # hit index -> worker indices
    hits = clips + attn
    for h, c in enumerate(clips):
        k = min(int(r.integers(cfg.assignments[0], cfg.assignments[1] + 1)), n_workers)
        jobs[h] = sorted(int(i) for i in r.choice(n_workers, size=k, replace=False, p=weights / weights.sum()))
    active = sorted({w for ws in jobs.values() for w in ws})
    for w in active:  # every worker meets an attention check, some two
        n = 2 if (len(attn) > 1 and r.random() < 0.3) else 1
        for a in r.choice(len(attn), size=n, replace=False):
            jobs.setdefault(len(clips) + int(a), []).append(w)

    rows = []
    n_assign = 0
    attention: dict[int, list[float]] = {}  # worker -> agreement on each attention check
    for h, clip in enumerate(hits):
        ws = sorted(jobs.get(h, []))
        if not ws:
            continue
        hit_id = token(seed, "hit", h, length=30, alphabet=UPPER)
        created = t_create + h * 2
        fixed = [hit_id, hit_type, TITLE, DESCRIPTION, KEYWORDS, cfg.reward, mturk_date(created), str(len(ws)),
                 f"BatchId:{batch_id};OriginalHitTemplateId:{928390000 + batch_id % 997};", "3600", "259200",
                 mturk_date(created + 7 * 86400), "", ""]
        accepts = []
        for w in ws:
            ra = stream(seed, "crowd", "assignment", h, w)
            accepts.append((created + int(ra.uniform(60, 2.5 * 86400)), w, ra))
        for accept, w, ra in sorted(accepts):
            wk = workers[w]
            ans = answer(clip, wk, ra)
            if h >= len(clips):
                attention.setdefault(w, []).append(agreement(ans["spans"], gold[clip["clip_id"]]))
            d = clip["duration"]
            work = int(d * (ra.uniform(0.8, 2.0) if wk.spammer else ra.uniform(4.0, 12.0)) + ra.integers(5, 40))
            submit = accept + work
            status, approval, rejection, feedback = "Approved", "", "", ""
            u = ra.random()
            if (wk.spammer and u < cfg.reject_spammer) or (not wk.spammer and u < cfg.reject_other):
                status = "Rejected"
                rejection = mturk_date(submit + int(ra.uniform(3600, 2 * 86400)))
                feedback = "Your spans do not match the clip (failed quality check)."
            elif ra.random() < cfg.pending:
                status = "Submitted"
            else:
                approval = mturk_date(submit + int(ra.uniform(3600, 2.5 * 86400)))
            assignment_id = token(seed, "assignment", h, w, length=30, alphabet=UPPER)
            rows.append(fixed + [assignment_id, wk.id, status, mturk_date(accept), mturk_date(submit),
                                 mturk_date(submit + 259200), approval, rejection, feedback, str(work),
                                 _rate(wk.history_approved, wk.history_total), _rate(*wk.last30), _rate(*wk.last7)]
                        + _hit_inputs(clip) + [json.dumps(ans, separators=(",", ":"), ensure_ascii=False)])
            n_assign += 1

    buf = io.StringIO()
    wr = csv.writer(buf, quoting=csv.QUOTE_ALL, lineterminator="\r\n")
    wr.writerow(HEADER)
    wr.writerows(rows)  # rows end before Approve/Reject, as real downloads do
    ibuf = io.StringIO()
    iw = csv.writer(ibuf, lineterminator="\n")
    iw.writerow(INPUT_COLUMNS)
    for c in hits:
        iw.writerow(_hit_inputs(c))

    truth = {}
    for i, wk in enumerate(workers):
        if i not in active:
            continue
        t = wk.to_json()
        ag = attention.get(i, [])
        t["attention_agreement"] = [round(a, 6) for a in ag]
        t["attention_passed"] = bool(ag) and max(ag) >= ATTENTION_MIN_AGREEMENT
        truth[wk.id] = t
    return Batch(ibuf.getvalue(), buf.getvalue(), truth, gold, n_assign)
