"""Realism of the synthetic talks (algorithms.md §8), on a bigger in-memory run (no files written)."""

from collections import Counter

import numpy as np
import pytest

from tgt_dataset.skeletons import CANONICAL, CANONICAL_BONES
from tgt_dataset.synth.config import make_config
from tgt_dataset.synth.forms import FORMS
from tgt_dataset.synth.lexicon import SYNONYM_TO_CONCEPT
from tgt_dataset.synth.motion import ELBOW_MIN_DEG
from tgt_dataset.synth.realism import real_phase_ranges
from tgt_dataset.synth.talk import generate_talk, gesture_rows, phase_rows

N_TALKS, CLIPS = 10, 8
J = CANONICAL.index


@pytest.fixture(scope="module")
def talks():
    cfg = make_config(talks=N_TALKS, seed=11, clips_per_talk=CLIPS)
    return [generate_talk(i, cfg) for i in range(N_TALKS)]


@pytest.fixture(scope="module")
def rows(talks):
    return [r for t in talks for r in gesture_rows(t)]


def test_type_proportions_near_the_ted_gesture_type_dataset(rows):
    n = Counter(r["type"] for r in rows)
    total = sum(n.values())
    assert total > 300
    for t, target in (("Beat", 0.48), ("Imagistic", 0.30), ("No-Gesture", 0.22)):
        assert abs(n[t] / total - target) < 0.06, (t, n[t] / total)


def test_gesture_lengths(rows):
    d = np.array([r["end"] - r["start"] for r in rows if r["type"] != "No-Gesture"])
    assert 1.0 <= np.median(d) <= 2.5  # "most gestures last 1-2 s"
    assert np.mean((d >= 0.8) & (d <= 3.0)) > 0.7


def test_phase_durations_within_the_real_ranges(talks, realdata):
    real = real_phase_ranges(realdata / "gesture_phase")
    durs = {}
    for t in talks:
        for r in phase_rows(t):
            durs.setdefault(r["phase"], []).append(r["end"] - r["start"])
    for phase in ("preparation", "stroke", "hold", "retraction", "rest"):
        lo, hi = real[phase]
        med = float(np.median(durs[phase]))
        assert 0.9 * lo <= med <= 1.1 * hi, (phase, med, (lo, hi))
    # holds follow some strokes, not all (real: about a third)
    assert 0.15 < len(durs["hold"]) / len(durs["stroke"]) < 0.6


def test_bone_lengths_constant_and_joint_limits(talks):
    for t in talks:
        P = t.motion.canonical
        assert np.isfinite(P).all()
        lengths = np.stack([np.linalg.norm(P[:, c] - P[:, p], axis=-1) for p, c in CANONICAL_BONES], 1)
        assert lengths.std(axis=0).max() < 1e-9
        for s in "lr":
            u = P[:, J(f"{s}_shoulder")] - P[:, J(f"{s}_elbow")]
            f = P[:, J(f"{s}_wrist")] - P[:, J(f"{s}_elbow")]
            cos = (u * f).sum(-1) / np.linalg.norm(u, axis=-1) / np.linalg.norm(f, axis=-1)
            ang = np.degrees(np.arccos(np.clip(cos, -1, 1)))
            assert ang.min() >= ELBOW_MIN_DEG - 0.5 and ang.max() <= 180.0
            # wrists stay in front of the body, above the knees and within an arm's reach of the shoulder
            w = P[:, J(f"{s}_wrist")]
            assert (w[:, 2] > -0.15).all() and (w[:, 1] > -0.3).all()
            reach = np.linalg.norm(w - P[:, J(f"{s}_shoulder")], axis=-1)
            assert reach.max() <= t.speaker.arm_length + 1e-9


def _wrist_speed(t):
    w = t.motion.canonical[:, [J("l_wrist"), J("r_wrist")]]
    return np.linalg.norm(np.gradient(w, axis=0), axis=-1) * t.fps  # (T, 2)


def test_strokes_are_fast_and_rests_still(talks):
    peaks, rest_speeds, all_max, acc_max = [], [], [], []
    for t in talks:
        v = _wrist_speed(t)
        all_max.append(v.max())
        w = t.motion.canonical[:, [J("l_wrist"), J("r_wrist")]]
        acc_max.append((np.linalg.norm(np.diff(w, 2, axis=0), axis=-1) * t.fps ** 2).max())
        for r in gesture_rows(t):
            hands = [0, 1] if r["hands"] == "both" else [0 if r["hands"] == "left" else 1]
            if r["type"] == "No-Gesture":
                a, b = int(r["start"] * t.fps), int(r["end"] * t.fps)
                rest_speeds.append(np.percentile(v[a:b], 90))
            elif np.isfinite(r["stroke_start"]):
                a, b = int(r["stroke_start"] * t.fps), int(np.ceil(r["stroke_end"] * t.fps)) + 1
                peaks.append(v[a:b, hands].max())
    peaks = np.array(peaks)
    # real strokes peak around 1-2 m/s at the wrist; a damped regressor's would not
    assert np.median(peaks) > 0.7 and np.percentile(peaks, 10) > 0.3
    assert max(all_max) < 4.5 and max(acc_max) < 100.0  # no teleports
    assert np.median(rest_speeds) < 0.15  # no-gesture spans: the hands barely move


def test_beat_strokes_land_on_audio_keyframes(talks):
    n = on_kf = on_motion = 0
    for t in talks:
        for c in t.clips:
            kf = c.audio_frame0 + c.keyframes
            for g in c.plans:
                if g.type != "Beat":
                    continue
                hands = [J("l_wrist"), J("r_wrist")] if g.hands == "both" else [J(f"{g.hands[0]}_wrist")]
                for h in g.hits:
                    f = int(round(h * t.fps))
                    n += 1
                    on_kf += np.min(np.abs(kf - f)) == 0
                    # the hand is at the bottom of its beat at the stroke's frame: a local minimum of height
                    y = t.motion.canonical[f - 2:f + 3, hands[0], 1]
                    on_motion += abs(int(np.argmin(y)) - 2) <= 1
    assert n > 100
    assert on_kf / n > 0.98  # beat strokes are on audio keyframes (a beat span without one strikes mid-span)
    assert on_motion / n > 0.9


def test_imagistic_strokes_overlap_their_concept_words(talks):
    n = overlap = 0
    for t in talks:
        for c in t.clips:
            for g in c.plans:
                if g.type != "Imagistic":
                    continue
                words = [c.words[i] for i in g.rep]
                assert all(SYNONYM_TO_CONCEPT.get(w.text.lower()) == g.concept for w in words)
                (s0, s1), = [(a, b) for name, a, b in g.phases if name == "stroke"]
                w0, w1 = words[0].start, words[-1].end
                n += 1
                overlap += s0 <= w1 + 0.1 and s1 >= w0 - 0.1
                assert g.start <= s0 < s1 <= g.end
    assert n > 50 and overlap / n > 0.9


def test_imagistic_forms_differ_by_concept(talks):
    """The same concept gives similar wrist paths; different concepts different ones (a library can cluster)."""
    paths = {}
    for t in talks:
        P = t.motion.canonical
        for c in t.clips:
            for g in c.plans:
                if g.type != "Imagistic" or g.hands != "both":
                    continue
                (s0, s1), = [(a, b) for name, a, b in g.phases if name == "stroke"]
                a, b = int(s0 * t.fps), int(s1 * t.fps) + 1
                d = P[b - 1, J("l_wrist")] - P[b - 1, J("r_wrist")]
                paths.setdefault(g.concept, []).append(np.linalg.norm(d))
    # the forms that end with the hands wide apart (big, grow, apart, ...) against those that end with them
    # close together (small, shrink, together, ...): each kind is in these talks
    end_out = {c: FORMS[c].path[-1][0] for c in paths}
    wide = [d for c, ds in paths.items() if end_out[c] >= 0.3 for d in ds]
    close = [d for c, ds in paths.items() if end_out[c] <= 0.1 for d in ds]
    assert len(wide) >= 5 and len(close) >= 5, paths
    assert np.median(wide) > np.median(close) + 0.25
