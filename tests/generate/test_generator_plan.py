"""The generator's plan on small libraries with fake text models: every selected imagistic word gets a gesture
with its stroke on the word, joins are velocity-continuous, rest only at long pauses, and the paper preset."""

import numpy as np
import pytest

from library_build.generate import (GeneratorConfig, hermite_merge, motion_energy, place_stroke, stroke_frame)
from tgt_dataset.motion.warp import merge_gestures
from tgt_dataset.records import WordTiming
from tgt_dataset.errors import TgtError
from tgt_dataset.testing.audio import SR, tone_bursts


def timed(text, pause_after=(), pause=1.5, step=0.4):
    out, t = [], 0.1
    for w in text.split():
        out.append(WordTiming(w, t, t + 0.3))
        t += step + (pause if w in pause_after else 0.0)
    return out


def test_place_stroke_lands_the_peak_on_the_target():
    t = np.arange(40)
    m = np.zeros((40, 13, 3))
    m[:, 10, 0] = np.cumsum(np.exp(-0.5 * ((t - 25) / 3.0) ** 2))  # right wrist: fastest at frame 25
    st = stroke_frame(m, 25)
    assert abs(st - 25) <= 1
    for lo, hi, target in ((0, 30, 12), (5, 80, 60), (0, 12, 3)):
        out, at = place_stroke(m, st, target, lo, hi, max_stretch=1.5)
        assert out.shape[0] == hi - lo and at == target - lo
        assert abs(int(np.argmax(motion_energy(out, 25))) - at) <= 2


def test_every_selected_imagistic_word_gets_a_gesture_on_its_word(generator):
    words = timed("we really saw the huge ball and the wall then")
    m = generator.generate(speech=generator.speak(words=words))
    img = [p for p in m.plan if p.get("library") == "imagistic"]
    assert [p["selected_word"] for p in img] == ["huge", "ball", "wall"]
    for p in img:
        w = words[p["word_index"]]
        assert round(w.start * 25) - 1 <= p["stroke_frame"] <= round(w.end * 25) + 1
    spans = [(p["start_frame"], p["end_frame"]) for p in m.plan]
    assert spans[0][0] == 0 and all(a[1] == b[0] for a, b in zip(spans, spans[1:]))
    assert m.positions.shape[0] == spans[-1][1] + generator.cfg.rest_frames


def test_paper_preset_takes_one_top_word_per_run(generator):
    words = timed("we really saw the huge ball and the wall then")
    cfg = GeneratorConfig.preset_config("paper")
    assert (cfg.window, cfg.sample, cfg.blend, cfg.join) == (5, "cluster", 7, "linear")
    m = generator.generate(speech=generator.speak(words=words), config=cfg)
    runs = [p for p in m.plan if p["type"] == "Imagistic"]
    assert all(p["library"] == "imagistic" and "stroke_frame" not in p for p in runs)
    assert len(runs) < 3 and all(p["preset"] == "paper" for p in m.plan)
    with pytest.raises(TgtError, match="unknown preset"):
        GeneratorConfig.preset_config("fancy")


def test_rest_only_at_long_pauses(generator):
    speech = generator.speak(words=timed("we really saw the huge ball and then it was far gone", ("and",)))
    rests = [p for p in generator.generate(speech=speech).plan if p.get("rest")]
    assert len(rests) == 1
    pause_start, pause_end = speech.words[6].end * 25, speech.words[7].start * 25
    assert pause_start <= rests[0]["start_frame"] < rests[0]["end_frame"] <= pause_end
    short = generator.speak(words=timed("we really saw the huge ball and then it was far gone", ("and",), 0.5))
    assert not [p for p in generator.generate(speech=short).plan if p.get("rest")]


def test_hermite_joins_are_velocity_continuous():
    a = np.linspace(0, 1, 20)[:, None] * np.ones((20, 2))  # moving right at 1/19 per frame
    b = np.ones((20, 2)) * 0.3 + np.linspace(0, -1, 20)[:, None]  # somewhere else, moving left
    for merge in (hermite_merge, merge_gestures):
        m = merge([a, b], blend=7)
        assert m.shape == (40, 2)
    h, lin = hermite_merge([a, b], blend=7), merge_gestures([a, b], blend=7)
    acc_h = np.abs(np.diff(h, n=2, axis=0)).max()
    acc_l = np.abs(np.diff(lin, n=2, axis=0)).max()
    assert acc_h < 0.5 * acc_l
    v = np.diff(h, axis=0)
    np.testing.assert_allclose(v[18], v[17], atol=0.02)  # leaving a: as fast as a moved
    np.testing.assert_allclose(v[27], v[28], atol=0.02)  # arriving in b: as fast as b moves


def test_random_and_default_share_the_speech_length(generator):
    speech = generator.speak(words=timed("so the huge wall and the tiny ball then"))
    ours = generator.generate(speech=speech, seed=1)
    rnd = generator.generate(speech=speech, method="random", seed=1)
    assert ours.positions.shape == rnd.positions.shape
    assert np.isfinite(ours.positions).all() and np.isfinite(rnd.positions).all()
    again = generator.generate(speech=speech, seed=1)
    np.testing.assert_array_equal(again.positions, ours.positions)


def test_beats_land_their_motion_keyframes_on_the_audio_keyframes(generator):
    """Recorded speech with a burst on each word, all of them Beat words: every beat span has motion keyframes,
    and each lands on an audio keyframe of its span."""
    words = timed("we really never ever did it very much", step=0.4)
    audio = tone_bursts([0.5 * (w.start + w.end) for w in words], dur=words[-1].end + 0.3, sr=SR)
    m = generator.generate(speech=generator.speak(audio=audio, sample_rate=SR, words=words))
    beats = [p for p in m.plan if p.get("library") == "beat"]
    assert beats and sum(len(p["motion_keyframes"]) for p in beats) >= 3
    for p in beats:
        assert p["motion_keyframes"] and set(p["motion_keyframes"]) <= set(p["audio_keyframes"])
        assert all(p["start_frame"] <= k < p["end_frame"] for k in p["audio_keyframes"])
