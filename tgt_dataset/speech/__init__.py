"""Speech: text to speech with per-word timings (eSpeak NG) and intensity keyframes for beat gestures."""
from .keyframes import audio_keyframes, intensity_envelope, praat_intensity_db
from .tts import (EspeakTTS, Speech, TTSBackend, get_tts, read_word_timings_json, write_wav,
                  write_word_timings_json)

__all__ = ["Speech", "TTSBackend", "EspeakTTS", "get_tts", "write_wav", "write_word_timings_json",
           "read_word_timings_json", "intensity_envelope", "audio_keyframes", "praat_intensity_db"]
