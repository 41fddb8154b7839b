"""The lightweight generator (the paper's Figure 1): speech with word timings -> per-word gesture types ->
runs of words per type -> imagistic / beat / no-gesture retrievals from the libraries -> merged motion.

Everything here is in-memory and reusable: a robot keeps a `Generator` loaded and calls `generate()` per
utterance. File outputs are written by `generate_outputs.py`, the CLI by `generate_stage.py`."""

from __future__ import annotations

import logging
import time
from dataclasses import dataclass, field
from typing import Protocol

import numpy as np

from tgt_dataset.errors import TgtError
from tgt_dataset.records import GESTURE_TYPES, WordTiming
from tgt_dataset.skeletons import CANONICAL
from tgt_dataset.motion.warp import merge_gestures, resample_length
from tgt_dataset.speech.keyframes import audio_keyframes

log = logging.getLogger(__name__)
METHODS = ("ours", "random", "robot")


class TypePredictor(Protocol):
    def predict_words(self, words: list[str]) -> list[tuple[str, dict[str, float]]]: ...


class WordScorer(Protocol):
    def score_words(self, words: list[str]) -> np.ndarray: ...


@dataclass(frozen=True)
class GeneratorConfig:
    fps: float = 25.0
    blend: int = 7  # frames of linear interpolation between consecutive gestures (authors: 7 at 25 fps)
    smooth_sigma: float = 1.0  # light Gaussian smoothing of the merged motion, in frames (0: off)
    rest_frames: int = 12  # frames to reach the rest pose at the end (a robot ends at rest)
    max_stretch: float = 1.6  # an imagistic gesture is stretched at most this much; the rest of its span holds
    min_span_frames: int = 10  # a run of words shorter than this joins its neighbour (no 2-frame gestures)
    random_chunk_words: int = 8  # the random baseline's chunk size
    robot_segment_words: int = 15  # the paper feeds the robot baseline 15-word segments


@dataclass
class Speech:
    audio: np.ndarray | None
    sample_rate: int
    words: list[WordTiming]
    duration: float


@dataclass
class Motion:
    """Generated co-speech motion: canonical 3D joints (T, 13, 3), root-relative metres, at `fps`."""

    positions: np.ndarray
    fps: float
    speech: Speech
    word_types: list[str]
    plan: list[dict] = field(default_factory=list)
    method: str = "ours"
    timings_ms: dict = field(default_factory=dict)

    @property
    def duration(self) -> float:
        return self.positions.shape[0] / self.fps

    @property
    def frame_types(self) -> list[str]:
        """The gesture type of every frame (from the plan; the trailing rest frames are '')."""
        out = [""] * self.positions.shape[0]
        for p in self.plan:
            for f in range(p["start_frame"], min(p["end_frame"], len(out))):
                out[f] = p["type"]
        return out


def word_runs(types: list[str]) -> list[tuple[int, int, str]]:
    """Consecutive words of the same type -> (first, last exclusive, type)."""
    runs, start = [], 0
    for i in range(1, len(types) + 1):
        if i == len(types) or types[i] != types[start]:
            runs.append((start, i, types[start]))
            start = i
    return runs


def span_frames(words: list[WordTiming], runs, duration: float, fps: float) -> list[tuple[int, int]]:
    """Frame range of each run: from its first word's start to the next run's first word (the first run from
    0, the last to the end of speech), so the spans tile the utterance."""
    n_total = max(1, int(round(duration * fps)))
    starts = [0] + [int(round(words[a].start * fps)) for a, _, _ in runs[1:]]
    ends = starts[1:] + [n_total]
    out = []
    for s, e in zip(starts, ends):
        s = min(max(s, out[-1][1] if out else 0), n_total - 1)
        out.append((s, max(e, s + 1)))
    return out


def merge_short_runs(runs, words: list[WordTiming], duration: float, fps: float, min_frames: int):
    """Join runs whose span is shorter than min_frames into a neighbour; the joined run takes the type of
    the longer part (a gesture needs time for its phases)."""
    runs = list(runs)
    while len(runs) > 1:
        spans = span_frames(words, runs, duration, fps)
        lengths = [b - a for a, b in spans]
        i = int(np.argmin(lengths))
        if lengths[i] >= min_frames:
            break
        j = i - 1 if i > 0 and (i == len(runs) - 1 or lengths[i - 1] <= lengths[i + 1]) else i + 1
        a, b = sorted((i, j))
        typ = runs[a][2] if lengths[a] >= lengths[b] else runs[b][2]
        runs[a:b + 1] = [(runs[a][0], runs[b][1], typ)]
    return runs


def retarget(motion: np.ndarray, bone_lengths: np.ndarray) -> np.ndarray:
    """Keep every bone's direction, impose the target bone lengths (gestures come from different speakers;
    one body makes merged gestures continuous)."""
    m = np.asarray(motion, np.float64)
    out = np.zeros_like(m)
    out[:, 0] = 0.0
    for c, p in enumerate(CANONICAL.parents):
        if p < 0:
            continue
        d = m[:, c] - m[:, p]
        n = np.linalg.norm(d, axis=-1, keepdims=True)
        d = np.where(n > 1e-9, d / np.maximum(n, 1e-9), 0.0)
        out[:, c] = out[:, p] + d * bone_lengths[c]
    return out


def median_bone_lengths(motions: list[np.ndarray]) -> np.ndarray:
    lengths = np.zeros(CANONICAL.n_joints)
    for c, p in enumerate(CANONICAL.parents):
        if p >= 0:
            vals = np.concatenate([np.linalg.norm(m[:, c] - m[:, p], axis=-1) for m in motions])
            lengths[c] = float(np.nanmedian(vals))
    return lengths


def rest_pose(bone_lengths: np.ndarray) -> np.ndarray:
    """A neutral standing pose with the arms hanging slightly forward, for the end of an utterance."""
    from tgt_dataset.export.bvh import _REST_DIRS

    pose = np.zeros((CANONICAL.n_joints, 3))
    dirs = dict(_REST_DIRS, l_elbow=(0.05, -1, 0.1), r_elbow=(-0.05, -1, 0.1), l_wrist=(0, -1, 0.35),
                r_wrist=(0, -1, 0.35), nose=(0, 0.2, 1))
    for c, p in enumerate(CANONICAL.parents):
        if p >= 0:
            d = np.asarray(dirs[CANONICAL.joint_names[c]], float)
            pose[c] = pose[p] + d / np.linalg.norm(d) * bone_lengths[c]
    return pose


def fit_length(motion: np.ndarray, n: int, max_stretch: float) -> np.ndarray:
    """Stretch a gesture to n frames, but by at most `max_stretch` (it holds its last pose afterwards)."""
    length = motion.shape[0]
    if n <= length * max_stretch:
        return resample_length(motion, n)
    body = resample_length(motion, int(length * max_stretch))
    return np.concatenate([body, np.repeat(body[-1:], n - body.shape[0], axis=0)])


class Generator:
    """Holds the libraries, the text models and the TTS; `generate()` is cheap to call repeatedly."""

    def __init__(self, libraries, classifier: TypePredictor | None = None, word_selector: WordScorer | None = None,
                 tts=None, config: GeneratorConfig = GeneratorConfig(), robot=None, encoder=None):
        self.libraries = libraries
        self.classifier = classifier
        self.word_selector = word_selector
        self.tts = tts
        self.cfg = config
        self.robot = robot
        if abs(libraries.fps - config.fps) > 1e-6:
            raise TgtError(f"libraries are at {libraries.fps} fps but the generator is set to {config.fps}")
        self.bones = median_bone_lengths([libraries.beat.store[i] for i in range(min(len(libraries.beat), 200))]
                                         if libraries.has("beat") else [self._any_motion()])
        self.rest = rest_pose(self.bones)

    def _any_motion(self) -> np.ndarray:
        for name in ("imagistic", "no_gesture"):
            if self.libraries.has(name):
                return getattr(self.libraries, name).store[0]
        raise TgtError(f"{self.libraries.path}: no library to generate from")

    # -- speech ------------------------------------------------------------------------------------------
    def speak(self, text: str | None = None, audio: np.ndarray | None = None, sample_rate: int = 0,
              words: list[WordTiming] | None = None) -> Speech:
        if audio is not None or words is not None:
            if not words:
                raise TgtError("real speech needs its word timings (words=<file>)")
            dur = len(audio) / sample_rate if audio is not None else max(w.end for w in words)
            return Speech(audio, sample_rate, list(words), max(dur, max(w.end for w in words)))
        if not text or not text.split():
            raise TgtError("nothing to say: give text=... (or audio= and words=)")
        if self.tts is None:
            raise TgtError("no TTS backend loaded and no real speech given")
        s = self.tts.synthesize(text)
        return Speech(s.audio, s.sample_rate, list(s.words), s.duration)

    # -- the three methods -------------------------------------------------------------------------------
    def generate(self, text: str | None = None, *, method: str = "ours", seed: int = 0, speech: Speech | None = None,
                 audio=None, sample_rate: int = 0, words=None) -> Motion:
        if method not in METHODS:
            raise TgtError(f"unknown method {method!r}; expected one of {METHODS}")
        t0 = time.perf_counter()
        speech = speech or self.speak(text, audio, sample_rate, words)
        t1 = time.perf_counter()
        rng = np.random.default_rng(seed)
        if not speech.words:
            raise TgtError("the speech has no words")
        if method == "ours":
            parts, plan, types = self._ours(speech, rng)
        elif method == "random":
            parts, plan, types = self._random(speech, rng)
        else:
            if self.robot is None:
                raise TgtError("method=robot needs the robot library (robot_library=<dir>)")
            parts, plan, types = self.robot.plan(speech, self.cfg, rng)
        parts = [retarget(p, self.bones) for p in parts]
        merged = merge_gestures(parts, blend=self.cfg.blend, sigma=self.cfg.smooth_sigma)
        rest = np.linspace(merged[-1], self.rest, self.cfg.rest_frames + 1)[1:]
        positions = np.concatenate([merged, rest]).astype(np.float32)
        t2 = time.perf_counter()
        return Motion(positions, self.cfg.fps, speech, types, plan, method,
                      {"speech_ms": 1000 * (t1 - t0), "motion_ms": 1000 * (t2 - t1)})

    def _word_types(self, speech: Speech) -> tuple[list[str], list[dict]]:
        if self.classifier is None:
            raise TgtError("method=ours needs the gesture-type classifier (classifier=<dir>)")
        pred = self.classifier.predict_words([w.text for w in speech.words])
        return [t for t, _ in pred], [p for _, p in pred]

    def _ours(self, speech: Speech, rng):
        fps = self.cfg.fps
        types, probs = self._word_types(speech)
        runs = merge_short_runs(word_runs(types), speech.words, speech.duration, fps, self.cfg.min_span_frames)
        spans = span_frames(speech.words, runs, speech.duration, fps)
        text = [w.text for w in speech.words]
        scores = self.word_selector.score_words(text) if self.word_selector is not None else None
        akf = np.zeros(0, np.int64)
        if speech.audio is not None:
            akf, _ = audio_keyframes(speech.audio, speech.sample_rate, fps=fps)
        parts: list[np.ndarray | None] = [None] * len(runs)
        plan: list[dict] = []
        for i, ((a, b, typ), (f0, f1)) in enumerate(zip(runs, spans)):
            n = f1 - f0
            entry = {"words": text[a:b], "word_range": [a, b], "type": typ, "start_frame": f0, "end_frame": f1,
                     "start": f0 / fps, "end": f1 / fps}
            if typ == "Imagistic" and self.libraries.has("imagistic"):
                local = scores[a:b] if scores is not None else np.ones(b - a)
                pick = a + int(np.argmax(local))
                r = self.libraries.imagistic.query([pick], text, rng=rng)[0]
                parts[i] = fit_length(r.motion, n, self.cfg.max_stretch)
                entry.update(library="imagistic", entry_id=r.entry_id, selected_word=text[pick],
                             word_score=float(scores[pick]) if scores is not None else None,
                             matched_word=r.detail.get("word"), cluster=int(r.detail.get("cluster", -1)),
                             similarity=float(r.detail.get("similarity", np.nan)))
            elif typ == "Beat" and self.libraries.has("beat"):
                local = akf[(akf >= f0) & (akf < f1)] - f0
                r = self.libraries.beat.query(local, n)
                parts[i] = r.motion
                entry.update(library="beat", entry_id=r.entry_id, audio_keyframes=(local + f0).tolist(),
                             motion_keyframes=(np.asarray(r.keyframes) + f0).tolist())
            else:
                entry.update(library="no_gesture")
            plan.append(entry)
        self._fill_no_gesture(parts, plan)
        return parts, plan, types

    def _fill_no_gesture(self, parts: list, plan: list[dict]) -> None:
        """No-gesture spans last: each takes the Labanotation of its neighbours' facing ends."""
        from tgt_dataset.motion.laban import labanotation_from_positions

        def laban(m, which):
            return labanotation_from_positions(np.asarray(m)[[which]], "canonical")[0]

        for i, entry in enumerate(plan):
            if parts[i] is not None:
                continue
            n = entry["end_frame"] - entry["start_frame"]
            prev = next((parts[j] for j in range(i - 1, -1, -1) if parts[j] is not None), None)
            nxt = next((parts[j] for j in range(i + 1, len(parts)) if parts[j] is not None), None)
            prev_l = laban(prev, -1) if prev is not None else laban(self.rest[None], 0)
            next_l = laban(nxt, 0) if nxt is not None else laban(self.rest[None], 0)
            r = self.libraries.no_gesture.query(prev_l, next_l, n)
            parts[i] = r.motion
            entry.update(library="no_gesture", entry_id=r.entry_id, cost=float(r.detail.get("cost", np.nan)),
                         prev_laban=prev_l.tolist(), next_laban=next_l.tolist())

    def _random(self, speech: Speech, rng):
        """The paper's random baseline: gestures drawn at random from the dataset (all three libraries),
        one per chunk of words, stretched to the chunk."""
        fps, k = self.cfg.fps, self.cfg.random_chunk_words
        pools = [(name, getattr(self.libraries, name)) for name in ("imagistic", "beat", "no_gesture")
                 if self.libraries.has(name)]
        sizes = np.array([len(lib.store) for _, lib in pools], float)
        n_words = len(speech.words)
        runs = [(a, min(a + k, n_words), "") for a in range(0, n_words, k)]
        spans = span_frames(speech.words, runs, speech.duration, fps)
        parts, plan = [], []
        for (a, b, _), (f0, f1) in zip(runs, spans):
            li = int(rng.choice(len(pools), p=sizes / sizes.sum()))
            name, lib = pools[li]
            j = int(rng.integers(len(lib.store)))
            parts.append(resample_length(lib.store[j], f1 - f0))
            plan.append({"words": [w.text for w in speech.words[a:b]], "word_range": [a, b], "type": "random",
                         "library": name, "entry_id": str(lib.entries["id"].iloc[j]), "start_frame": f0,
                         "end_frame": f1, "start": f0 / fps, "end": f1 / fps})
        return parts, plan, ["random"] * n_words
