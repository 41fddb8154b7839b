"""Audio keyframes (algorithms.md §5) on synthetic bursts with known times and on real speech."""
from pathlib import Path

import numpy as np
import pytest
import soundfile as sf

from tgt_dataset.errors import TgtError
from tgt_dataset.speech import espeak
from tgt_dataset.speech.keyframes import audio_keyframes, intensity_envelope
from tgt_dataset.testing.audio import SR, tone_bursts

REALDATA = Path(__file__).resolve().parents[2].parent / "shared" / "realdata"
ARCTIC = REALDATA / "speech" / "arctic_a0007.wav"


def test_five_bursts_give_five_keyframes_at_their_centres():
    centres = [0.4, 1.0, 1.6, 2.3, 3.0]
    kf, env = audio_keyframes(tone_bursts(centres), SR, fps=25)
    assert len(kf) == 5
    assert np.abs(kf - np.round(np.array(centres) * 25)).max() <= 1, kf


def test_trailing_silence_is_cut():
    kf, env = audio_keyframes(tone_bursts([0.5, 1.0], dur=4.0), SR)
    # the last burst ends at 1.1 s (frame 27); the doubly smoothed tail reaches ~8 frames further, not to 4 s
    assert 28 <= len(env) <= 40 and len(kf) == 2


def test_envelope_is_log_of_praat_db():
    # a 0.5-amplitude sine: rms 0.3536 Pa -> 84.95 dB re 2e-5 Pa -> log(84.95) - 3 = 1.442
    x = 0.5 * np.sin(2 * np.pi * 220 * np.arange(SR) / SR)
    env = intensity_envelope(x, SR)
    assert len(env) == 25  # frames 0..24 on the 0.04 s grid; Praat's 24 frames start at 0.04 s
    assert np.allclose(env[3:-3], np.log(84.95) - 3, atol=5e-3)


def test_digital_silence_is_zero_not_nan():
    kf, env = audio_keyframes(np.zeros(SR, np.float32), SR)
    assert kf.size == 0 and env.size == 0
    x = tone_bursts([0.5], dur=1.0)
    x[SR // 2 + 2000:] = 0.0  # Praat reports -300 dB here
    assert np.isfinite(intensity_envelope(x, SR)).all()


def test_int16_input_is_scaled():
    x = tone_bursts([0.5, 1.5], dur=2.0)
    a = audio_keyframes(x, SR)[0]
    b = audio_keyframes((x * 32768).astype(np.int16), SR)[0]
    assert a.tolist() == b.tolist()


@pytest.mark.parametrize("audio, match", [(np.zeros((SR, 2)), "mono"), (np.zeros(500), "shorter")])
def test_bad_audio_errors(audio, match):
    with pytest.raises(TgtError, match=match):
        audio_keyframes(audio, SR)


@pytest.mark.realdata
@pytest.mark.skipif(not ARCTIC.is_file(), reason=f"real sample {ARCTIC} is absent (needs ../shared/realdata)")
def test_real_speech_keyframes():
    x, sr = sf.read(ARCTIC, dtype="float32")
    kf, env = audio_keyframes(x, sr)
    dur = len(x) / sr
    assert len(env) == round(dur * 25)  # a noise floor of ~43 dB is above the gate, so nothing is cut
    assert 1.0 <= len(kf) / dur <= 4.0  # syllable-ish rate; measured: 8 keyframes in 4.0 s
    assert (np.diff(kf) >= 2).all()
    # keyframes sit on speech (louder than the envelope's median); the recipe's 20 dB gate is below this
    # file's ~43 dB noise floor, so a ripple in the trailing noise can add one (measured: 1 of 8, frame 91)
    assert (env[kf] > np.median(env)).mean() >= 0.75


@pytest.mark.skipif(not espeak.available(), reason="libespeak-ng is not installed (apt install espeak-ng)")
def test_tts_keyframes_fall_inside_words():
    from tgt_dataset.speech.tts import EspeakTTS
    sp = EspeakTTS().synthesize("Hello world, this is a short test of beat keyframes.")
    kf, env = audio_keyframes(sp.audio, sp.sample_rate)
    assert len(kf) >= 5
    t = kf / 25
    inside = [any(w.start - 0.04 <= x <= w.end + 0.04 for w in sp.words) for x in t]
    assert all(inside), list(zip(t, inside))
    assert len(env) <= int(np.ceil(sp.words[-1].end * 25)) + 8  # cut near the end of the last word
