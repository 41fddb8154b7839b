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
from tgt_dataset.motion.warp import merge_gestures
from tgt_dataset.speech.keyframes import audio_keyframes
from tgt_dataset.speech.tts import Speech
from tgt_dataset.timeseries import resample_length

log = logging.getLogger(__name__)
METHODS = ("ours", "random", "robot")


class TypePredictor(Protocol):
    def predict_words(self, words: list[str]) -> list[tuple[str, dict[str, float]]]: ...


class WordScorer(Protocol):
    def score_words(self, words: list[str]) -> np.ndarray: ...


@dataclass(frozen=True)
class GeneratorConfig:
    """How text becomes motion. The defaults are this project's choices (docs/decisions/generator.md);
    `GeneratorConfig.preset("paper")` is the authors' generator (5-word window, a random member of the matched
    cluster, the top word of each imagistic run stretched over the run, a 7-frame linear blend)."""

    fps: float = 25.0
    preset: str = "default"  # the name of the preset these values came from (recorded in plans)
    blend: int = 7  # frames of each join between consecutive gestures (authors: 7 at 25 fps)
    join: str = "hermite"  # hermite: cubic, position- and velocity-continuous | linear: the authors' ramp
    smooth_sigma: float = 0.0  # Gaussian smoothing of the merged motion, in frames (0: off; 1 suited the per-frame lifter)
    rest_frames: int = 12  # frames to reach the rest pose at the end (a robot ends at rest)
    max_stretch: float = 1.6  # an imagistic gesture is stretched at most this much; the rest of its span holds
    min_span_frames: int = 10  # a run of words shorter than this joins its neighbour (no 2-frame gestures)
    random_chunk_words: int = 8  # the random baseline's chunk size
    robot_segment_words: int = 15  # the paper feeds the robot baseline 15-word segments
    window: int | None = None  # classifier smoothing window in words (None: the one chosen on validation)
    sample: str = "word"  # imagistic sampling: word (members near the matched word) | cluster (any member)
    imagistic_words: str = "selected"  # selected: every word scored at/above the selector's threshold (at
    #   least the run's top word) gets a gesture | top: only the run's top word (the authors')
    stroke_align: bool = True  # put each imagistic gesture's stroke (its motion-energy peak) on its word
    rest_pause_s: float = 1.0  # silent pauses at least this long go to rest (no-gesture motion); 0: never
    no_gesture: str = "hold"  # hold: a no-gesture span holds its retrieved entry's median pose | motion: plays it
    beat_max_speedup: float = 2.0  # a beat's motion plays at most this much faster than recorded: audio keyframes
    #   closer than that are not all hit (0: every matched keyframe, the authors')
    beat_shorten: str = "interpolate"  # a beat gesture squeezed onto closer audio keyframes: interpolate (resampled)
    #   | drop (evenly spaced original frames, the authors': uneven frame steps, more jerk)
    torso_sigma: float = 100.0  # Gaussian smoothing of the torso joints (pelvis, spine, neck, head, shoulders,
    #   hips) in frames, on top of smooth_sigma; 0: off

    @classmethod
    def preset_config(cls, name: str = "default", **overrides) -> "GeneratorConfig":
        if name not in PRESETS:
            raise TgtError(f"unknown preset {name!r}; expected one of {', '.join(PRESETS)}")
        return cls(**{**PRESETS[name], "preset": name, **{k: v for k, v in overrides.items() if v is not None}})


PRESETS = {
    "default": {},
    "paper": {"window": 5, "sample": "cluster", "imagistic_words": "top", "stroke_align": False, "join": "linear",
              "blend": 7, "smooth_sigma": 0.0, "rest_pause_s": 0.0, "no_gesture": "motion", "torso_sigma": 0.0,
              "beat_shorten": "drop", "beat_max_speedup": 0.0},
}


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


def _chain_matrix() -> np.ndarray:
    """(J, J) 0/1: row a, column c is 1 when joint a's bone is on the chain from the root to joint c."""
    a = np.zeros((CANONICAL.n_joints, CANONICAL.n_joints))
    for c in range(CANONICAL.n_joints):
        j = c
        while CANONICAL.parents[j] >= 0:
            a[j, c] = 1.0
            j = CANONICAL.parents[j]
    return a


_BONE_CHILDREN = np.array([c for c, p in enumerate(CANONICAL.parents) if p >= 0])
_BONE_PARENTS = np.array([CANONICAL.parents[c] for c in _BONE_CHILDREN])
_CHAINS = _chain_matrix()


def retarget(motion: np.ndarray, bone_lengths: np.ndarray) -> np.ndarray:
    """Keep every bone's direction, impose the target bone lengths (gestures come from different speakers;
    one body makes merged gestures continuous). The root stays at the origin."""
    m = np.asarray(motion, np.float64)
    d = m[:, _BONE_CHILDREN] - m[:, _BONE_PARENTS]
    n = np.linalg.norm(d, axis=-1, keepdims=True)
    bones = np.zeros_like(m)
    bones[:, _BONE_CHILDREN] = np.where(n > 1e-9, d / np.maximum(n, 1e-9), 0.0) * \
        np.asarray(bone_lengths, np.float64)[_BONE_CHILDREN, None]
    return np.swapaxes(np.swapaxes(bones, 1, 2) @ _CHAINS, 1, 2)  # each joint: the sum of the bones down to it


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


def motion_energy(motion: np.ndarray, fps: float, sigma: float = 2.0) -> np.ndarray:
    """(T,) summed speed of both wrists (m/s), Gaussian-smoothed over `sigma` frames: a gesture's stroke is its
    peak."""
    from scipy.ndimage import gaussian_filter1d

    m = np.asarray(motion, np.float64)
    if len(m) < 2:
        return np.zeros(len(m))
    idx = [CANONICAL.index("l_wrist"), CANONICAL.index("r_wrist")]
    v = np.linalg.norm(np.diff(m[:, idx], axis=0), axis=-1).sum(axis=1) * fps
    v = np.concatenate([v[:1], v])
    return gaussian_filter1d(v, sigma, mode="nearest") if sigma > 0 else v


def stroke_frame(motion: np.ndarray, fps: float) -> int:
    """The frame of a gesture's stroke: the peak of its motion energy."""
    return int(np.argmax(motion_energy(motion, fps))) if len(motion) else 0


def place_stroke(motion: np.ndarray, stroke: int, target: int, lo: int, hi: int, max_stretch: float
                 ) -> tuple[np.ndarray, int]:
    """Fit a gesture into frames [lo, hi) with its stroke frame on `target` (lo <= target < hi).

    The part before the stroke fills [lo, target) and the part after fills [target, hi): each is stretched by at
    most `max_stretch` or cropped away from the stroke (a gesture squeezed into a short window loses some
    preparation or retraction, not speed); what is left of the window holds the gesture's first / last pose
    (joined smoothly by the merge). -> ((hi - lo) frames, the frame of the stroke inside them)."""
    n, target = hi - lo, int(np.clip(target, lo, hi - 1)) - lo
    m = np.asarray(motion)
    stroke = int(np.clip(stroke, 0, len(m) - 1))

    def fit(piece: np.ndarray, frames: int, keep_end: bool) -> np.ndarray:
        if frames <= 0:
            return piece[:0]
        if len(piece) >= frames:  # crop, keeping the end next to the stroke
            return piece[-frames:] if keep_end else piece[:frames]
        stretched = resample_length(piece, min(frames, max(len(piece), int(len(piece) * max_stretch))))
        pad = np.repeat(stretched[:1] if keep_end else stretched[-1:], frames - len(stretched), axis=0)
        return np.concatenate([pad, stretched] if keep_end else [stretched, pad])

    before = fit(m[:stroke + 1], target + 1, keep_end=True)  # frames lo .. target (stroke included)
    after = fit(m[stroke:], n - target, keep_end=False)[1:]  # frames target + 1 .. hi - 1
    return np.concatenate([before, after]).astype(np.float32), target


def hermite_merge(parts: list[np.ndarray], blend: int, sigma: float = 0.0) -> np.ndarray:
    """Consecutive motions joined end to start: the first `blend` frames of each following part are replaced
    by a cubic Hermite curve from the previous part's last pose and velocity to the following part's pose and
    velocity at frame `blend`, so position and velocity are continuous at every join (the authors' linear ramp
    keeps the position continuous only). The total length is the sum of the lengths."""
    from scipy.ndimage import gaussian_filter1d

    parts = [np.asarray(g, dtype=np.float64) for g in parts if len(g)]
    if not parts:
        raise ValueError("nothing to merge")
    out = [parts[0]]
    for nxt in parts[1:]:
        prev_all = out[-1]
        nxt = nxt.copy()
        n = min(blend, len(nxt) - 1)
        if n >= 1:
            p0 = prev_all[-1]
            v0 = prev_all[-1] - prev_all[-2] if len(prev_all) > 1 else np.zeros_like(p0)
            p1 = nxt[n]
            v1 = 0.5 * (nxt[min(n + 1, len(nxt) - 1)] - nxt[n - 1])
            steps = n + 1  # the curve runs from the previous last frame (t=0) to nxt[n] (t=1)
            t = (np.arange(1, n + 1) / steps).reshape((-1,) + (1,) * (nxt.ndim - 1))
            h00, h10 = 2 * t ** 3 - 3 * t ** 2 + 1, t ** 3 - 2 * t ** 2 + t
            h01, h11 = -2 * t ** 3 + 3 * t ** 2, t ** 3 - t ** 2
            nxt[:n] = h00 * p0 + h10 * steps * v0 + h01 * p1 + h11 * steps * v1
        out.append(nxt)
    merged = np.concatenate(out, axis=0)
    if sigma > 0:
        merged = gaussian_filter1d(merged, sigma, axis=0, mode="nearest")
    return merged


TORSO = tuple(CANONICAL.index(n) for n in ("pelvis", "spine", "neck", "head", "nose", "l_shoulder", "r_shoulder",
                                              "l_hip", "r_hip"))


def smooth_torso(motion: np.ndarray, sigma: float, bones: np.ndarray) -> np.ndarray:
    """Gaussian smoothing (sigma frames) of the torso joints only, then the bone lengths restored (the arms keep
    their directions, attached to the smoothed shoulders)."""
    from scipy.ndimage import gaussian_filter1d

    m = np.asarray(motion, np.float64).copy()
    m[:, TORSO] = gaussian_filter1d(m[:, TORSO], sigma, axis=0, mode="nearest")
    return retarget(m, bones)


def long_pauses(words: list[WordTiming], min_pause_s: float, fps: float) -> list[tuple[int, int]]:
    """Word indices (i, i + 1) with a silence of at least min_pause_s between them, as (i, i + 1) pairs."""
    if min_pause_s <= 0:
        return []
    return [(i, i + 1) for i in range(len(words) - 1) if words[i + 1].start - words[i].end >= min_pause_s]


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
        self.shared_encoder = None  # a SharedTextPass when the text models share one encoder (generate_stage)
        if abs(libraries.fps - config.fps) > 1e-6:
            raise TgtError(f"libraries are at {libraries.fps} fps but the generator is set to {config.fps}")
        self.bones = median_bone_lengths([libraries.beat.store[i] for i in range(min(len(libraries.beat), 200))]
                                         if libraries.has("beat") else [self._any_motion()])
        self.rest = self._rest_pose()

    def _rest_pose(self) -> np.ndarray:
        """The body at rest: the median pose of the no-gesture library (the speakers' own resting posture, on
        the generator's bone lengths); the generic hanging-arms pose when there is no such library."""
        if self.libraries.has("no_gesture") and len(self.libraries.no_gesture.store):
            frames = self.libraries.no_gesture.store.positions
            med = np.nanmedian(np.asarray(frames[:: max(1, len(frames) // 5000)], np.float64), axis=0)
            if np.isfinite(med).all():
                return retarget(med[None], self.bones)[0]
        return rest_pose(self.bones)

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
        return self.tts.synthesize(text)

    # -- the three methods -------------------------------------------------------------------------------
    def generate(self, text: str | None = None, *, method: str = "ours", seed: int = 0, speech: Speech | None = None,
                 audio=None, sample_rate: int = 0, words=None, config: GeneratorConfig | None = None,
                 analysis: "TextAnalysis | None" = None) -> Motion:
        """config: another preset for this call (e.g. GeneratorConfig.preset_config("paper")); analysis: the
        text models' outputs for this speech when already computed (analyse())."""
        if method not in METHODS:
            raise TgtError(f"unknown method {method!r}; expected one of {METHODS}")
        cfg = config or self.cfg
        t0 = time.perf_counter()
        speech = speech or self.speak(text, audio, sample_rate, words)
        t1 = time.perf_counter()
        rng = np.random.default_rng(seed)
        if not speech.words:
            raise TgtError("the speech has no words")
        timings = {"speech_ms": 1000 * (t1 - t0)}
        if method == "ours":
            if analysis is None:
                analysis = self.analyse(speech)
            timings["text_models_ms"] = analysis.ms
            parts, plan, types = self._ours(speech, rng, cfg, analysis)
        elif method == "random":
            parts, plan, types = self._random(speech, rng, cfg)
        else:
            if self.robot is None:
                raise TgtError("method=robot needs the robot library (robot_library=<dir>)")
            parts, plan, types = self.robot.plan(speech, cfg, rng)
            parts = [robot_on_body(p, self.rest, self.bones) for p in parts]
        t2 = time.perf_counter()
        parts = [retarget(p, self.bones) for p in parts]
        if cfg.join == "hermite":
            merged = hermite_merge(parts, blend=cfg.blend, sigma=cfg.smooth_sigma)
        else:
            merged = merge_gestures(parts, blend=cfg.blend, sigma=cfg.smooth_sigma)
        if cfg.torso_sigma > 0:
            merged = smooth_torso(merged, cfg.torso_sigma, self.bones)
        tail = hermite_merge([merged[-2:], np.repeat(self.rest[None], cfg.rest_frames, axis=0)],
                             blend=cfg.rest_frames - 1)[2:] if cfg.join == "hermite" and cfg.rest_frames > 1 else \
            np.linspace(merged[-1], self.rest, cfg.rest_frames + 1)[1:]
        positions = np.concatenate([merged, tail]).astype(np.float32)
        t3 = time.perf_counter()
        timings.update(retrieval_ms=1000 * (t2 - t1) - timings.get("text_models_ms", 0.0),
                       merge_ms=1000 * (t3 - t2), motion_ms=1000 * (t3 - t1))
        return Motion(positions, cfg.fps, speech, types, plan, method, timings)

    def analyse(self, speech: Speech) -> "TextAnalysis":
        """Run the text models once for an utterance: raw per-word type probabilities, selector scores and the
        imagistic library's word embeddings (each preset smooths and thresholds them its own way)."""
        t0 = time.perf_counter()
        text = [w.text for w in speech.words]
        if self.classifier is None:
            raise TgtError("method=ours needs the gesture-type classifier (classifier=<dir>)")
        shared = getattr(self, "shared_encoder", None)
        if shared is not None:
            raw, scores, emb = shared.analyse(text)
        else:
            raw = _raw_type_probs(self.classifier, text)
            scores = self.word_selector.score_words(text) if self.word_selector is not None else None
            emb = None
        labels = tuple(getattr(self.classifier, "labels", GESTURE_TYPES))
        thr = float(getattr(self.word_selector, "threshold", 0.5)) if self.word_selector is not None else 0.5
        return TextAnalysis(labels, raw, scores, thr, emb, 1000 * (time.perf_counter() - t0))

    def _word_types(self, analysis: "TextAnalysis", cfg: GeneratorConfig) -> tuple[list[str], np.ndarray]:
        from tgt_dataset.text.word_probs import smooth_probs

        window = cfg.window if cfg.window is not None else int(getattr(self.classifier, "window", 1))
        probs = smooth_probs(analysis.raw_probs, window) if analysis.smoothable else analysis.raw_probs
        return [analysis.labels[int(i)] for i in np.argmax(probs, axis=1)], probs

    def _imagistic(self, index: int, text: list[str], analysis: "TextAnalysis", rng, cfg: GeneratorConfig):
        lib = self.libraries.imagistic
        if analysis.embeddings is None:  # once per utterance, whatever the number of imagistic words
            analysis.embeddings = np.asarray(lib.embed(text))
        return lib.query_embedding(analysis.embeddings[index], rng, sample=cfg.sample)

    def _segments(self, speech: Speech, types: list[str], cfg: GeneratorConfig) -> list[dict]:
        """Runs of same-type words as frame spans tiling the utterance; silent pauses of at least
        cfg.rest_pause_s are carved out as rest spans; an imagistic span starts up to 0.4 s early (from its
        neighbour) so the preparation comes before its word."""
        fps = cfg.fps
        runs = merge_short_runs(word_runs(types), speech.words, speech.duration, fps, cfg.min_span_frames)
        spans = span_frames(speech.words, runs, speech.duration, fps)
        segs = [{"a": a, "b": b, "type": t, "f0": f0, "f1": f1} for (a, b, t), (f0, f1) in zip(runs, spans)]
        margin = int(round(0.15 * fps))
        for i, _ in long_pauses(speech.words, cfg.rest_pause_s, fps):
            p0 = int(round(speech.words[i].end * fps)) + margin
            p1 = int(round(speech.words[i + 1].start * fps)) - margin
            if p1 - p0 < cfg.min_span_frames:
                continue
            k = next((k for k, s_ in enumerate(segs) if s_["f0"] <= p0 < s_["f1"] and s_["type"] != "rest"), None)
            if k is None:
                continue
            sg = segs[k]
            p1 = min(p1, sg["f1"])
            before = dict(sg, b=i + 1, f1=p0)
            rest = {"a": i + 1, "b": i + 1, "type": "rest", "f0": p0, "f1": p1}
            after = dict(sg, a=i + 1, f0=p1)
            new = [before, rest]
            if after["a"] < after["b"] and after["f1"] - after["f0"] >= cfg.min_span_frames:
                new.append(after)
            else:
                rest["f1"] = sg["f1"]
                if after["a"] < after["b"] and k + 1 < len(segs):  # its words join the next span
                    segs[k + 1]["a"] = after["a"]
            if before["f1"] - before["f0"] < cfg.min_span_frames:  # too short to gesture: rest from the start
                rest["f0"] = before["f0"]
                new.remove(before)
            segs[k:k + 1] = new
        lead = int(round(0.4 * fps))
        for k in range(1, len(segs)):
            if segs[k]["type"] == "Imagistic":
                room = (segs[k - 1]["f1"] - segs[k - 1]["f0"]) - cfg.min_span_frames
                shift = max(0, min(lead, room))
                segs[k - 1]["f1"] -= shift
                segs[k]["f0"] -= shift
        return segs

    def _ours(self, speech: Speech, rng, cfg: GeneratorConfig | None = None, analysis: "TextAnalysis | None" = None):
        cfg = cfg or self.cfg
        analysis = analysis or self.analyse(speech)
        fps = cfg.fps
        types, _ = self._word_types(analysis, cfg)
        text = [w.text for w in speech.words]
        scores = analysis.scores
        if cfg.stroke_align or cfg.rest_pause_s > 0:
            segs = self._segments(speech, types, cfg)
        else:  # the authors' plan: runs of words, nothing else
            runs = merge_short_runs(word_runs(types), speech.words, speech.duration, fps, cfg.min_span_frames)
            segs = [{"a": a, "b": b, "type": t, "f0": f0, "f1": f1}
                    for (a, b, t), (f0, f1) in zip(runs, span_frames(speech.words, runs, speech.duration, fps))]
        akf = np.zeros(0, np.int64)
        if speech.audio is not None and any(sg["type"] == "Beat" for sg in segs):
            akf, _ = audio_keyframes(speech.audio, speech.sample_rate, fps=fps)
        parts: list[np.ndarray | None] = []
        plan: list[dict] = []
        for sg in segs:
            a, b, typ, f0, f1 = sg["a"], sg["b"], sg["type"], sg["f0"], sg["f1"]
            n = f1 - f0
            base = {"words": text[a:b], "word_range": [a, b], "type": "No-Gesture" if typ == "rest" else typ,
                    "start_frame": f0, "end_frame": f1, "start": f0 / fps, "end": f1 / fps}
            if typ == "Imagistic" and self.libraries.has("imagistic") and b > a:
                local = scores[a:b] if scores is not None else np.ones(b - a)
                top = a + int(np.argmax(local))
                picks = [top]
                if cfg.imagistic_words == "selected" and scores is not None:
                    picks = sorted(set([a + int(i) for i in np.flatnonzero(local >= analysis.threshold)]) | {top})
                if not cfg.stroke_align:
                    r = self._imagistic(top, text, analysis, rng, cfg)
                    parts.append(fit_length(r.motion, n, cfg.max_stretch))
                    plan.append(dict(base, **self._imagistic_detail(r, top, text, scores)))
                    continue
                targets = [int(np.clip(round(0.5 * (speech.words[p].start + speech.words[p].end) * fps), f0, f1 - 1))
                           for p in picks]
                bounds = [f0] + [(x + y) // 2 for x, y in zip(targets, targets[1:])] + [f1]
                for p, t, lo, hi in zip(picks, targets, bounds, bounds[1:]):
                    if hi <= lo:  # two words on one frame: the first one's gesture covers it
                        continue
                    r = self._imagistic(p, text, analysis, rng, cfg)
                    st = stroke_frame(r.motion, fps)
                    motion, at = place_stroke(r.motion, st, t, lo, hi, cfg.max_stretch)
                    parts.append(motion)
                    plan.append(dict(base, start_frame=lo, end_frame=hi, start=lo / fps, end=hi / fps,
                                     stroke_frame=lo + at, **self._imagistic_detail(r, p, text, scores)))
            elif typ == "Beat" and self.libraries.has("beat"):
                local = akf[(akf >= f0) & (akf < f1)] - f0
                r = self.libraries.beat.query(local, n, shorten=cfg.beat_shorten, max_speedup=cfg.beat_max_speedup)
                parts.append(r.motion)
                plan.append(dict(base, library="beat", entry_id=r.entry_id, audio_keyframes=(local + f0).tolist(),
                                 motion_keyframes=(np.asarray(r.keyframes) + f0).tolist()))
            else:
                parts.append(None)
                plan.append(dict(base, library="no_gesture", rest=typ == "rest"))
        self._fill_no_gesture(parts, plan, cfg)
        for p in plan:
            p["preset"] = cfg.preset
        return parts, plan, types

    @staticmethod
    def _imagistic_detail(r, pick: int, text: list[str], scores) -> dict:
        return dict(library="imagistic", entry_id=r.entry_id, selected_word=text[pick], word_index=int(pick),
                    word_score=float(scores[pick]) if scores is not None else None,
                    matched_word=r.detail.get("word"), cluster=int(r.detail.get("cluster", -1)),
                    similarity=float(r.detail.get("similarity", np.nan)))

    def _fill_no_gesture(self, parts: list, plan: list[dict], cfg: GeneratorConfig | None = None) -> None:
        """No-gesture spans last: each takes the Labanotation of its neighbours' facing ends; with
        cfg.no_gesture == "hold" the span holds the entry's median pose (the joins move into and out of it)."""
        hold = (cfg or self.cfg).no_gesture == "hold"
        from tgt_dataset.motion.laban import labanotation_from_positions

        def laban(m, which):
            return labanotation_from_positions(np.asarray(m)[[which]], "canonical")[0]

        for i, entry in enumerate(plan):
            if parts[i] is not None:
                continue
            n = entry["end_frame"] - entry["start_frame"]
            if n <= 0:
                parts[i] = np.zeros((0,) + self.rest.shape, np.float32)
                continue
            prev = next((parts[j] for j in range(i - 1, -1, -1) if parts[j] is not None and len(parts[j])), None)
            nxt = next((parts[j] for j in range(i + 1, len(parts)) if parts[j] is not None and len(parts[j])), None)
            prev_l = laban(prev, -1) if prev is not None else laban(self.rest[None], 0)
            next_l = laban(nxt, 0) if nxt is not None else laban(self.rest[None], 0)
            r = self.libraries.no_gesture.query(prev_l, next_l, n)
            if hold:
                m = np.asarray(r.motion)
                pose = np.median(m, axis=0) if not np.isnan(m).any() else np.nanmedian(m, axis=0)
                parts[i] = np.repeat(pose[None], n, axis=0)
            else:
                parts[i] = r.motion
            entry.update(library="no_gesture", entry_id=r.entry_id, cost=float(r.detail.get("cost", np.nan)),
                         prev_laban=prev_l.tolist(), next_laban=next_l.tolist())

    def _random(self, speech: Speech, rng, cfg: GeneratorConfig | None = None):
        """The paper's random baseline: gestures drawn at random from the dataset (all three libraries),
        one per chunk of words, stretched to the chunk (joined like the preset in use joins ours)."""
        cfg = cfg or self.cfg
        fps, k = cfg.fps, cfg.random_chunk_words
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


@dataclass
class TextAnalysis:
    """The text models' outputs for one utterance (one pass, shared by every preset)."""

    labels: tuple[str, ...]
    raw_probs: np.ndarray  # (n_words, n_labels) unsmoothed type probabilities (or one-hot predictions)
    scores: np.ndarray | None  # (n_words,) word-selector scores
    threshold: float
    embeddings: np.ndarray | None = None  # (n_words, d) words in context, for the imagistic query
    ms: float = 0.0
    smoothable: bool = True


def _raw_type_probs(classifier, text: list[str]) -> np.ndarray:
    """Unsmoothed per-word type probabilities (a predictor without word_probs: its predictions one-hot)."""
    if hasattr(classifier, "word_probs"):
        return np.asarray(classifier.word_probs([text], smooth=False)[0], np.float64)
    pred = classifier.predict_words(text)
    labels = tuple(getattr(classifier, "labels", GESTURE_TYPES))
    out = np.zeros((len(text), len(labels)))
    for i, (t, p) in enumerate(pred):
        for j, lab in enumerate(labels):
            out[i, j] = p.get(lab, 1.0 if lab == t else 0.0)
    return out


def robot_on_body(motion: np.ndarray, rest: np.ndarray, bones: np.ndarray) -> np.ndarray:
    """The robot's gestures on the generator's body: its arm bone directions (what a Labanotation score
    says) attached to the resting torso of the speakers the libraries come from (the score player's torso is
    a generic upright one), with the generator's bone lengths."""
    m = np.asarray(motion, np.float64)
    out = np.repeat(np.asarray(rest, np.float64)[None], len(m), axis=0)
    for name in ("l_elbow", "l_wrist", "r_elbow", "r_wrist"):
        c = CANONICAL.index(name)
        p = CANONICAL.parents[c]
        d = m[:, c] - m[:, p]
        d = d / np.maximum(np.linalg.norm(d, axis=-1, keepdims=True), 1e-9)
        out[:, c] = out[:, p] + d * bones[c]
    return out
