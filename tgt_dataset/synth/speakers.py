"""Synthetic speakers: body proportions, handedness, gesture amplitude and tempo, voice and idle behaviour.
A speaker is a pure function of (seed, speaker index)."""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np

from .rng import stream

REST_STYLES = ("clasped", "sides", "front")


@dataclass(frozen=True)
class Speaker:
    id: str
    # bone lengths, metres (constant for the speaker)
    torso_half: float  # pelvis->spine and spine->neck (the torso is one rigid segment, spine at its middle)
    neck_head: float  # neck -> head centre (the middle of the ears), vertical part
    shoulder_half: float  # neck -> shoulder, lateral part
    upper_arm: float  # shoulder -> elbow
    forearm: float  # elbow -> wrist
    hip_half: float  # pelvis -> hip
    thigh: float
    shank: float
    # behaviour
    handedness: str  # "right" | "left"
    amplitude: float  # gesture size factor (1 = average)
    tempo: float  # phase duration factor (>1 slower)
    beat_spacing: float  # minimum seconds between beat strokes
    bimanual_beats: float  # probability a beat gesture uses both hands
    bimanual_forms: float  # probability a two-handed imagistic form is done with both hands
    expressiveness: float  # shifts gesture-type choice: >0 gestures more, <0 less
    rest_style: str  # where the hands rest in no-gesture spans
    voice_rate_wpm: int
    voice_pitch: int
    breathing_hz: float
    sway: float  # torso sway amplitude, radians
    head_scan_deg: float  # head yaw wander amplitude, degrees

    @property
    def arm_length(self) -> float:
        return self.upper_arm + self.forearm

    def to_json(self) -> dict:
        return {k: (round(v, 6) if isinstance(v, float) else v) for k, v in asdict(self).items()}


def sample_speaker(seed: int, index: int) -> Speaker:
    r = stream(seed, "speaker", index)
    s = float(np.clip(r.normal(1.0, 0.055), 0.86, 1.14))  # overall body scale

    def n(mean, sd, lo, hi):
        return round(float(np.clip(r.normal(mean, sd), lo, hi)), 4)

    return Speaker(
        id=f"spk{index:05d}",
        torso_half=round(n(0.255, 0.012, 0.22, 0.29) * s, 4),
        neck_head=round(n(0.175, 0.01, 0.15, 0.2) * s, 4),
        shoulder_half=round(n(0.185, 0.012, 0.15, 0.22) * s, 4),
        upper_arm=round(n(0.30, 0.014, 0.26, 0.34) * s, 4),
        forearm=round(n(0.255, 0.012, 0.22, 0.29) * s, 4),
        hip_half=round(n(0.095, 0.008, 0.075, 0.12) * s, 4),
        thigh=round(n(0.44, 0.02, 0.39, 0.49) * s, 4),
        shank=round(n(0.42, 0.02, 0.37, 0.47) * s, 4),
        handedness="left" if r.random() < 0.12 else "right",
        amplitude=round(float(np.clip(np.exp(r.normal(0.0, 0.16)), 0.7, 1.4)), 4),
        tempo=round(float(np.clip(np.exp(r.normal(0.0, 0.08)), 0.82, 1.2)), 4),
        beat_spacing=n(0.38, 0.05, 0.28, 0.52),
        bimanual_beats=n(0.35, 0.15, 0.05, 0.8),
        bimanual_forms=n(0.85, 0.08, 0.6, 1.0),
        expressiveness=n(0.0, 0.35, -0.8, 0.8),
        rest_style=REST_STYLES[int(r.choice(3, p=[0.45, 0.25, 0.30]))],
        voice_rate_wpm=int(np.clip(round(r.normal(160, 12)), 130, 195)),
        voice_pitch=int(np.clip(round(r.normal(50, 12)), 20, 80)),
        breathing_hz=n(0.26, 0.03, 0.18, 0.34),
        sway=n(0.025, 0.008, 0.008, 0.045),
        head_scan_deg=n(16.0, 5.0, 6.0, 28.0),
    )


def talk_speaker_index(seed: int, talk: int, p_repeat: float) -> int:
    """Most talks have their own speaker; a few reuse an earlier talk's speaker (a pure function of the index)."""
    if talk == 0:
        return 0
    r = stream(seed, "talk-speaker", talk)
    if r.random() < p_repeat:
        return talk_speaker_index(seed, int(r.integers(0, talk)), p_repeat)
    return talk
