"""A simulated rater population for rating studies (tests, docs, power checks).

Each system has a known true mean on the 0-100 scale. An attentive rater rates a stimulus at
true mean + own bias + noise (clipped to 0-100, whole numbers); `stimulus_sd` adds a per-stimulus deviation
shared by every rater (the systems' stimuli differ from their system's mean). A mismatched-speech stimulus's true
mean is its reference system's minus `mismatch_penalty`; a given-answer check is answered as asked (+- 1).
Inattentive raters answer uniformly at random, never notice the checks and finish far faster than the videos
last. Pairwise: a rater prefers the stimulus with the higher perceived rating, "no preference" when the two are
within `tie_band`; on a five-level page the preference is "clearly" when the two differ by `strong_band` or more,
else "slightly", and a decided answer gives reasons: each of the page's listed reasons (not "Other") with
probability 0.35, at least one, and "Other" with a text in 5 % of answers (inattentive raters: a random level and
one random reason). The same model, vectorised, drives the many-study check of the analysis (analysis.py).
"""

from __future__ import annotations

import csv
import io
import json
from dataclasses import dataclass

import numpy as np

from tgt_dataset.errors import TgtError


@dataclass(frozen=True)
class RaterParams:
    bias_sd: float = 8.0  # a rater's own offset (some rate everything high)
    noise_sd: float = 12.0  # one rating's noise
    stimulus_sd: float = 0.0  # per-stimulus deviation from its system's mean, shared by the raters
    inattentive: float = 0.1  # fraction of raters answering at random
    low_approval: float = 0.05  # fraction of raters whose approval history fails the worker filter
    mismatch_penalty: float = 30.0  # how much worse the mismatched-speech stimulus is than its reference
    tie_band: float = 5.0  # pairwise: "no preference" when the perceived ratings are this close
    strong_band: float = 20.0  # pairwise five-level: "clearly better" when the perceived ratings differ this much
    velocity_slope: float = 0.0  # rating points per rad/s of a stimulus's mean arm angular velocity above the
    #   study's mean (the paper saw over-smooth, slow gestures rated low); 0: ratings ignore the motion's speed

    def __post_init__(self):
        if not np.isfinite(self.velocity_slope):
            raise TgtError(f"study simulate: velocity_slope must be a number, got {self.velocity_slope}")
        for k in ("bias_sd", "noise_sd", "stimulus_sd", "mismatch_penalty", "tie_band", "strong_band"):
            if not np.isfinite(getattr(self, k)) or getattr(self, k) < 0:
                raise TgtError(f"study simulate: {k} must be a number >= 0, got {getattr(self, k)}")
        for k in ("inattentive", "low_approval"):
            if not 0 <= getattr(self, k) <= 1:
                raise TgtError(f"study simulate: {k} must be a fraction in [0, 1], got {getattr(self, k)}")
        if self.strong_band < self.tie_band:
            raise TgtError(f"study simulate: strong_band ({self.strong_band}) must be at least tie_band "
                           f"({self.tie_band})")


REASON_RATE = 0.35  # each listed reason's chance in a decided simulated answer
OTHER_RATE = 0.05  # the chance of "Other" with a text


def five_level_answer(ids: list[str], d: float | None, reasons: list[str], attentive: bool, p: RaterParams,
                      rng: np.random.Generator) -> dict:
    """A five-level page's answer: d the perceived left - right difference (None: the rater was asked for "They
    are equal" and saw it)."""
    from .pairwise_votes import EQUAL, LEVELS, strength_of

    if d is None:
        level = EQUAL
    elif not attentive:
        level = LEVELS[int(rng.integers(len(LEVELS)))]
    elif abs(d) < p.tie_band:
        level = EQUAL
    else:
        side = "Left" if d > 0 else "Right"
        level = side + ("ClearlyBetter" if abs(d) >= p.strong_band else "SlightlyBetter")
    choice = "none" if level == EQUAL else (ids[0] if level.startswith("Left") else ids[1])
    chosen, other = [], ""
    if level != EQUAL and reasons:
        listed, other_value = reasons[:-1], reasons[-1]
        if not attentive:
            chosen = [reasons[int(rng.integers(len(reasons)))]]
        else:
            chosen = [r for r in listed if rng.random() < REASON_RATE]
            if not chosen and listed:
                chosen = [listed[int(rng.integers(len(listed)))]]
            if rng.random() < OTHER_RATE:
                chosen.append(other_value)
        if other_value in chosen:
            other = "simulated other reason"
    return {"choice": choice, "level": level, "strength": strength_of(level), "reasons": chosen,
            "other_reason": other}


def perceived(true: np.ndarray, bias: np.ndarray, attentive: np.ndarray, p: RaterParams,
              rng: np.random.Generator) -> np.ndarray:
    """Ratings (any shape; bias/attentive broadcast against it): attentive raters true + bias + noise, the others
    uniform 0..100; whole numbers in [0, 100]."""
    true = np.asarray(true, float)
    r = true + bias + rng.normal(0.0, p.noise_sd, size=true.shape)
    rand = rng.integers(0, 101, size=true.shape).astype(float)
    return np.where(attentive, np.clip(np.round(r), 0, 100), rand)


def parse_truth(truth, systems: list[str]) -> dict[str, float]:
    if not isinstance(truth, dict) or not truth:
        raise TgtError("study simulate: truth must be a mapping system -> true mean, e.g. "
                       "\"truth={ground_truth: 70, ours: 55}\"")
    missing = [s for s in systems if s not in truth]
    extra = [s for s in truth if s not in systems]
    if missing or extra:
        raise TgtError(f"study simulate: truth must give exactly the study's systems {systems}; "
                       + (f"missing {missing}" if missing else "") + ("; " if missing and extra else "")
                       + (f"not in the study {extra}" if extra else ""))
    out = {}
    for s, v in truth.items():
        try:
            out[s] = float(v)
        except (TypeError, ValueError):
            raise TgtError(f"study simulate: truth of {s!r} must be a number on the 0-100 scale, got {v!r}")
        if not 0 <= out[s] <= 100:
            raise TgtError(f"study simulate: truth of {s!r} must be on the 0-100 scale, got {v!r}")
    return out


def answer_session(key: dict, session: dict, truth: dict[str, float], bias: float, attentive: bool,
                   stim_dev: dict[str, float], p: RaterParams, rng: np.random.Generator) -> dict:
    """One rater's answer to a session, in the page's format."""
    from .pairwise_votes import key_answers, key_reasons

    stimuli = key["stimuli"]
    five = key_answers(key) == "five"
    reasons = key_reasons(key)

    def true_of(sid):
        st = stimuli[sid]
        t = truth[st["system"]] + stim_dev.get(sid, 0.0)
        return t - p.mismatch_penalty if st["kind"] == "mismatch" else t

    pages = {}
    for pg in session["pages"]:
        ids = pg["stimuli"]
        r = perceived(np.array([true_of(s) for s in ids]), bias, attentive, p, rng)
        if key["design"] == "parallel":
            ans = {s: int(v) for s, v in zip(ids, r)}
            if attentive:
                for s in ids:
                    if stimuli[s]["kind"] == "given":
                        ans[s] = int(np.clip(stimuli[s]["expected"] + rng.integers(-1, 2), 0, 100))
        elif five:
            given = attentive and any(stimuli[s]["kind"] == "given" for s in ids)
            ans = five_level_answer(ids, None if given else float(r[0] - r[1]), reasons, attentive, p, rng)
        else:
            if attentive and any(stimuli[s]["kind"] == "given" for s in ids):
                choice = "none"
            elif not attentive:
                choice = ["none", ids[0], ids[1]][int(rng.integers(3))]
            else:
                d = r[0] - r[1]
                choice = "none" if abs(d) < p.tie_band else (ids[0] if d > 0 else ids[1])
            ans = {"choice": choice}
        pages[pg["page"]] = ans
    return {"session": session["session"], "design": key["design"], "pages": pages, "comment": ""}


def simulate_results(key: dict, input_rows: list[dict], truth: dict[str, float], raters: int, p: RaterParams,
                     seed: int) -> tuple[str, dict]:
    """-> (an MTurk batch results CSV, the population's truth: who was inattentive, their biases)."""
    from tgt_dataset.synth.crowd import HEADER, UPPER, _rate, mturk_date
    from tgt_dataset.synth.rng import token

    if raters < 1:
        raise TgtError(f"study simulate: raters must be at least 1, got {raters}")
    rng = np.random.default_rng(seed)
    sessions = {s["session"]: s for s in key["sessions"]}
    rows_by_session = {r["session_id"]: r for r in input_rows}
    order = [r["session_id"] for r in input_rows if r["session_id"] in sessions]
    if not order:
        raise TgtError("study simulate: no row of input.csv names a session of the key")
    n_inatt = int(round(p.inattentive * raters))
    n_low = int(round(p.low_approval * raters))
    perm = rng.permutation(raters)
    inattentive = set(perm[:n_inatt].tolist())
    low = set(perm[n_inatt:n_inatt + n_low].tolist()) if n_low else set()
    bias = rng.normal(0.0, p.bias_sd, size=raters)
    stim_dev = {s: float(rng.normal(0.0, p.stimulus_sd)) for s in sorted(key["stimuli"])} if p.stimulus_sd else {}
    if p.velocity_slope:
        vel = {s: float(st.get("arm_angular_velocity", np.nan)) for s, st in key["stimuli"].items()}
        mean_v = float(np.nanmean(list(vel.values())))
        for s, v in vel.items():
            if np.isfinite(v):
                stim_dev[s] = stim_dev.get(s, 0.0) + p.velocity_slope * (v - mean_v)
    bookkeeping = HEADER[:HEADER.index("Last7DaysApprovalRate") + 1]
    header = list(bookkeeping) + ["Input.session_id", "Input.pages", "Answer.ratings", "Approve", "Reject"]
    buf = io.StringIO()
    w = csv.writer(buf, quoting=csv.QUOTE_MINIMAL, lineterminator="\n")
    w.writerow(header)
    t0 = 1_700_000_000.0
    hit_ids = {s: token(seed, "study-hit", s, length=30, alphabet=UPPER) for s in order}
    hit_type = token(seed, "study-hittype", length=30, alphabet=UPPER)
    workers = {}
    for r in range(raters):
        sess = order[r % len(order)]
        attentive = r not in inattentive
        wid = "A" + token(seed, "study-worker", r, length=13, alphabet=UPPER)
        ans = answer_session(key, sessions[sess], truth, float(bias[r]), attentive, stim_dev, p, rng)
        watch = float(sessions[sess].get("watch_seconds") or 60.0)
        work = watch * rng.uniform(1.3, 2.5) + rng.uniform(20, 90) if attentive else watch * rng.uniform(0.15, 0.6)
        accept = t0 + r * 97.0 + rng.uniform(0, 60)
        total = int(np.exp(rng.normal(np.log(800), 0.8))) + 120
        rate = rng.uniform(0.75, 0.88) if r in low else rng.uniform(0.95, 1.0)
        approved = int(np.floor(rate * total))
        rec = {k: "" for k in bookkeeping}
        rec.update({"HITId": hit_ids[sess], "HITTypeId": hit_type, "Title": "Rate the gestures of a speaking figure",
                    "Description": "Watch short videos of a figure speaking and rate its gestures",
                    "Keywords": "video, gesture, rating", "Reward": "$1.50", "CreationTime": mturk_date(t0 - 3600),
                    "MaxAssignments": str(int(np.ceil(raters / len(order)))),
                    "AssignmentDurationInSeconds": "3600", "AutoApprovalDelayInSeconds": "259200",
                    "AssignmentId": token(seed, "study-assignment", r, length=30, alphabet=UPPER), "WorkerId": wid,
                    "AssignmentStatus": "Submitted", "AcceptTime": mturk_date(accept),
                    "SubmitTime": mturk_date(accept + work), "WorkTimeInSeconds": str(int(round(work))),
                    "LifetimeApprovalRate": _rate(approved, total), "Last30DaysApprovalRate": _rate(approved, total),
                    "Last7DaysApprovalRate": _rate(approved, total)})
        w.writerow([rec[k] for k in bookkeeping] + [sess, rows_by_session[sess]["pages"],
                                                     json.dumps(ans, separators=(",", ":")), "", ""])
        workers[wid] = {"attentive": attentive, "bias": round(float(bias[r]), 4), "low_approval": r in low,
                        "session": sess}
    return buf.getvalue(), {"truth": truth, "params": p.__dict__, "workers": workers}
