"""TTS with word timings: counts, ordering, determinism, energy coverage, files, errors."""
import threading

import numpy as np
import pytest
import soundfile as sf

from tgt_dataset.errors import TgtError
from tgt_dataset.records import WordTiming
from tgt_dataset.speech import espeak
from tgt_dataset.speech.espeak import WordEvent
from tgt_dataset.speech.tts import (EspeakTTS, Speech, _token_starts, get_tts, read_word_timings_json, word_text,
                                    write_wav, write_word_timings_json)

needs_espeak = pytest.mark.skipif(not espeak.available(),
                                  reason="libespeak-ng is not installed (apt install espeak-ng)")

TEXTS = [
    "Hello world, this is a test.",
    "I paid $1,234.50 for 3 apples - really!",
    "Well... hmm — okay? Yes. Twenty-one well-known U.S. states",
    "déjà vu is fine, & so is 5 % of it.",
    "one",
]


@pytest.fixture(scope="module")
def tts():
    return EspeakTTS()


# ---- pure parts (no espeak needed)

def test_word_text_strips_edge_punctuation_only():
    assert [word_text(t) for t in ["really!", "(hi),", "don't", "U.S.", "$5", "—", "...", "well-known"]] == \
        ["really", "hi", "don't", "U.S", "$5", "—", "...", "well-known"]


def _toks(text):
    import re
    return [(m.start(), m.end(), m.group()) for m in re.finditer(r"\S+", text)]


def test_dash_event_moves_to_the_following_word():
    # espeak reports "a - b - c" as events on a, the first dash and the second dash
    ev = [WordEvent(0, 1, 0), WordEvent(2, 1, 221), WordEvent(6, 1, 566)]
    assert _token_starts(_toks("a - b - c"), ev, 1.0) == [0.0, None, 0.221, None, 0.566]


def test_spoken_symbol_keeps_its_event():
    ev = [WordEvent(0, 3, 0), WordEvent(4, 1, 300), WordEvent(6, 4, 540)]
    assert _token_starts(_toks("now & then"), ev, 1.0) == [0.0, 0.3, 0.54]


def test_misfiled_second_event_goes_to_the_eventless_word():
    # "déjà vu": espeak files the event of "vu" at text position 1 (inside "déjà")
    ev = [WordEvent(0, 4, 0), WordEvent(1, 4, 274), WordEvent(8, 2, 487)]
    assert _token_starts(_toks("déjà vu is"), ev, 1.0) == [0.0, 0.274, 0.487]


# ---- espeak

@needs_espeak
@pytest.mark.parametrize("text", TEXTS)
def test_one_timing_per_input_word_ordered_and_inside_audio(tts, text):
    sp = tts.synthesize(text)
    assert isinstance(sp, Speech) and sp.audio.dtype == np.float32 and sp.sample_rate > 0
    assert np.abs(sp.audio).max() <= 1.0
    assert len(sp.words) == len(text.split())
    assert all(isinstance(w, WordTiming) for w in sp.words)
    prev_end = 0.0
    for w in sp.words:
        assert prev_end <= w.start <= w.end <= sp.duration, (w, prev_end)
        prev_end = w.end
    assert sp.words[-1].end > sp.duration - 0.05  # the last word ends with the audio
    # every token with letters or digits is voiced
    for tok, w in zip(text.split(), sp.words):
        if any(c.isalnum() for c in tok):
            assert w.end - w.start > 0.03, (tok, w)


@needs_espeak
def test_word_texts_match_input(tts):
    sp = tts.synthesize("Hello world, this is a test.")
    assert [w.text for w in sp.words] == ["Hello", "world", "this", "is", "a", "test"]


@needs_espeak
def test_deterministic_even_after_other_settings(tts):
    a = tts.synthesize(TEXTS[0])
    EspeakTTS(rate_wpm=300, pitch=80).synthesize("something else entirely")
    b = tts.synthesize(TEXTS[0])
    assert a.audio.tobytes() == b.audio.tobytes() and a.words == b.words


@needs_espeak
def test_threads_get_their_own_results(tts):
    expected = {t: tts.synthesize(t).audio.tobytes() for t in TEXTS}
    got, errors = {}, []

    def work(t):
        try:
            got[t] = tts.synthesize(t).audio.tobytes()
        except Exception as e:  # pragma: no cover
            errors.append(e)
    threads = [threading.Thread(target=work, args=(t,)) for t in TEXTS]
    for th in threads:
        th.start()
    for th in threads:
        th.join()
    assert not errors and got == expected


@needs_espeak
def test_words_cover_the_audio_energy(tts):
    sp = tts.synthesize("The quick brown fox, which was very hungry, jumped over the lazy dog.")
    e = sp.audio.astype(np.float64) ** 2
    inside = np.zeros(len(e), bool)
    for w in sp.words:
        a, b = int(w.start * sp.sample_rate), int(np.ceil(w.end * sp.sample_rate))
        inside[a:b] = True
        seg = e[a:b]
        assert np.sqrt(seg.mean()) > 0.01, w  # each word interval holds speech
    assert e[inside].sum() / e.sum() > 0.995
    # the comma pauses fall between words, not inside them
    fox, which = sp.words[3], sp.words[4]
    assert which.start - fox.end > 0.1
    gap = sp.audio[int(fox.end * sp.sample_rate) + 1:int(which.start * sp.sample_rate)]
    assert np.abs(gap).max() < 1e-3


@needs_espeak
def test_faster_rate_gives_shorter_speech():
    slow = EspeakTTS(rate_wpm=120).synthesize(TEXTS[0]).duration
    fast = EspeakTTS(rate_wpm=320).synthesize(TEXTS[0]).duration
    assert fast < 0.6 * slow


@needs_espeak
def test_unvoiced_token_gets_zero_length_at_previous_end(tts):
    sp = tts.synthesize("we go — now")
    go, dash, now = sp.words[1:]
    assert dash.text == "—" and dash.start == dash.end == go.end < now.start


@needs_espeak
@pytest.mark.parametrize("kw, text, match", [
    ({}, "   ", "empty"),
    ({"rate_wpm": 10}, "hi", "rate_wpm"),
    ({"pitch": 101}, "hi", "pitch"),
    ({"voice": "no-such-voice"}, "hi", "unknown voice"),
])
def test_errors_are_one_line_tgt_errors(kw, text, match):
    with pytest.raises(TgtError, match=match) as e:
        EspeakTTS(**kw).synthesize(text)
    assert "\n" not in str(e.value)


def test_get_tts():
    assert get_tts("espeak", rate_wpm=200) == EspeakTTS(rate_wpm=200)
    with pytest.raises(TgtError, match="accepted: espeak"):
        get_tts("nope")
    with pytest.raises(TgtError, match="bad options"):
        get_tts("espeak", speed=3)


# ---- files

def test_timings_json_round_trip(tmp_path):
    words = [WordTiming("Hello", 0.0, 0.31), WordTiming("déjà", 0.4, 0.9)]
    p = tmp_path / "s.json"
    write_word_timings_json(p, words, sample_rate=22050, duration=1.0)
    assert read_word_timings_json(p) == words
    assert not list(tmp_path.glob(".*tmp"))  # no temp file left behind


@pytest.mark.parametrize("content, match", [
    ("{", "not valid JSON"),
    ('{"w": []}', '"words" list'),
    ('{"words": [{"word": "a", "start": 0}]}', r"words\[0\]"),
    ('{"words": [{"word": "a", "start": 2, "end": 1}]}', "start <= end"),
])
def test_timings_json_errors_name_the_file(tmp_path, content, match):
    p = tmp_path / "bad.json"
    p.write_text(content)
    with pytest.raises(TgtError, match=match) as e:
        read_word_timings_json(p)
    assert "bad.json" in str(e.value)


def test_write_wav(tmp_path):
    audio = (0.5 * np.sin(np.arange(2205) * 0.3)).astype(np.float32)
    p = tmp_path / "x.wav"
    write_wav(p, Speech(audio, 22050, []))
    back, sr = sf.read(p, dtype="float32")
    assert sr == 22050 and sf.info(p).subtype == "PCM_16"
    assert np.abs(back - audio).max() < 1e-4


@needs_espeak
def test_a_dead_helper_is_restarted(tts):
    before = tts.synthesize("one two").audio.tobytes()
    proc = espeak._helper["proc"]
    proc.kill()
    proc.wait()
    assert tts.synthesize("one two").audio.tobytes() == before
    assert espeak._helper["proc"] is not proc


@needs_espeak
def test_helper_whose_caller_is_gone_exits_without_a_traceback():
    """A worker stopped (Ctrl-C, SIGTERM) while its helper starts: the helper's answer meets a closed pipe."""
    import os
    import subprocess

    r, w = os.pipe()
    os.close(r)  # nobody will read the answer
    try:
        proc = subprocess.run(espeak.helper_argv(), stdin=subprocess.DEVNULL, stdout=w, stderr=subprocess.PIPE,
                              text=True, timeout=60)
    finally:
        os.close(w)
    assert proc.returncode == 0 and "Traceback" not in proc.stderr, proc.stderr[-1500:]
