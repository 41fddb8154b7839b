"""Audio keyframes for beat gestures (algorithms.md §5, the authors' recipe).

Praat intensity (parselmouth, dB) every 1/fps s -> clip(log(dB) - 3, 0) -> Gaussian σ=1 frame -> cut the
trailing silence after the last value above 1e-4 -> Gaussian σ=1 -> local maxima (order 1).
"Intensity" is Praat's dB value, exactly what the authors' ``Sound.to_intensity(...).values`` returned; the
normalisation is therefore log(dB) and gates out everything below e^3 ≈ 20.1 dB. Praat writes -300 dB for
digital silence (TTS pauses are exact zeros), where log is undefined: we map every value ≤ 1 dB to 0.
See docs/speech.md for the numbers behind this choice.
"""
from __future__ import annotations

import numpy as np

from tgt_dataset.errors import TgtError

MIN_PITCH = 100.0  # Praat's default; sets the analysis window to 6.4 / MIN_PITCH = 64 ms
SILENCE = 1e-4


def _as_mono_float(audio) -> np.ndarray:
    a = np.asarray(audio)
    if a.ndim != 1:
        raise TgtError(f"audio keyframes: expected mono audio of shape (samples,), got {a.shape}")
    if np.issubdtype(a.dtype, np.integer):  # PCM integers -> [-1, 1]
        a = a / float(np.iinfo(a.dtype).max + 1)
    return a.astype(np.float64)


def praat_intensity_db(audio, sr: int, time_step: float = 0.04) -> tuple[np.ndarray, np.ndarray]:
    """Praat's intensity contour: (frame centre times in s, dB re 2e-5 Pa with samples taken as Pa)."""
    import parselmouth

    a = _as_mono_float(audio)
    window = 6.4 / MIN_PITCH
    if len(a) / sr < window + time_step:
        raise TgtError(f"audio keyframes: audio of {len(a) / sr:.3f} s is shorter than Praat's "
                       f"{window + time_step:.3f} s minimum")
    intensity = parselmouth.Sound(a, sampling_frequency=sr).to_intensity(minimum_pitch=MIN_PITCH, time_step=time_step)
    return np.asarray(intensity.xs()), np.asarray(intensity.values[0], dtype=np.float64)


def intensity_envelope(audio, sr: int, time_step: float = 0.04) -> np.ndarray:
    """clip(log(dB) - 3, 0) on the frame grid k * time_step (frame k is the frame at time k * time_step).

    Praat's first frame is centred about one step into the sound (it needs half a window of signal), so its
    frame j is placed at k = round(t_j / time_step); earlier frames repeat the first value. Without this the
    keyframes come out about one frame early."""
    times, db = praat_intensity_db(audio, sr, time_step)
    env = np.clip(np.log(np.maximum(db, 1.0)) - 3.0, 0.0, None)  # ≤ 1 dB (incl. Praat's -300) -> 0
    k0 = int(round(times[0] / time_step))
    return np.concatenate([np.full(k0, env[0]), env])


def audio_keyframes(audio, sr: int, fps: float = 25) -> tuple[np.ndarray, np.ndarray]:
    """-> (keyframe frame indices at `fps`, the smoothed envelope they are maxima of).

    The envelope is cut after its last value above 1e-4, so its length is the number of speech frames."""
    from scipy.ndimage import gaussian_filter1d  # imported here: scipy.signal alone takes ~1 s to import
    from scipy.signal import argrelextrema

    env = gaussian_filter1d(intensity_envelope(audio, sr, 1.0 / fps), sigma=1)
    loud = np.flatnonzero(env > SILENCE)
    if loud.size == 0:  # silence: no keyframes
        return np.zeros(0, dtype=np.int64), np.zeros(0)
    env = gaussian_filter1d(env[: loud[-1] + 1], sigma=1)
    return argrelextrema(env, np.greater, order=1)[0].astype(np.int64), env
