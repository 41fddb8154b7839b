"""Small annotated 3D corpora with known concepts, written with write_corpus, for the library tests.

Arms are posed by forward kinematics from bone angles in the body frame (theta from up, phi from forward
towards the speaker's left), so each concept is a distinct sequence of arm key poses; instances vary in timing,
angles (a few degrees), body yaw and length. Beats are forearm strokes; no-gestures hold one of a few rest
poses and drift slowly to another, so their first and last Labanotation differ from entry to entry."""

from __future__ import annotations

import zlib
from pathlib import Path

import numpy as np

from tgt_dataset.artifacts import artifact_writer
from tgt_dataset.corpus import CorpusData, write_corpus
from tgt_dataset.motion.playback import FOREARM_M, REST_POSE, UPPER_ARM_M
from tgt_dataset.records import GestureAnnotation, PoseSequence, Segment, WordTiming

FPS = 25.0
CONCEPT_WORDS = {
    "round": ("ball", "circle", "globe"), "big": ("huge", "enormous", "giant"), "up": ("rise", "climb", "lift"),
    "here": ("this", "here"), "away": ("gone", "away", "far"), "small": ("tiny", "little"),
    "wall": ("wall", "barrier"), "open": ("open", "welcome"),
}
FILLER = ("the", "and", "we", "so", "it", "was", "really", "then", "of", "a", "to", "that", "you", "know")
REST = REST_POSE - REST_POSE[0]  # pelvis at the origin (root_rel_m)
SH = {"r": 8, "l": 5}
EL = {"r": 9, "l": 6}
WR = {"r": 10, "l": 7}


def direction(theta, phi):
    """Degrees -> (..., 3) unit vectors in project axes (+x left, +y up, +z forward)."""
    t, p = np.radians(theta), np.radians(phi)
    return np.stack([np.sin(t) * np.sin(p), np.cos(t), np.sin(t) * np.cos(p)], axis=-1)


def pose_arms(angles: np.ndarray, yaw_deg: float = 0.0) -> np.ndarray:
    """(T, 4, 2) (theta, phi) of r-upper, r-fore, l-upper, l-fore -> (T, 13, 3) canonical positions."""
    t = angles.shape[0]
    pos = np.repeat(REST[None], t, axis=0).astype(np.float64)
    for side, (u, f) in (("r", (0, 1)), ("l", (2, 3))):
        pos[:, EL[side]] = pos[:, SH[side]] + UPPER_ARM_M * direction(angles[:, u, 0], angles[:, u, 1])
        pos[:, WR[side]] = pos[:, EL[side]] + FOREARM_M * direction(angles[:, f, 0], angles[:, f, 1])
    c, s = np.cos(np.radians(yaw_deg)), np.sin(np.radians(yaw_deg))
    rot = np.array([[c, 0, s], [0, 1, 0], [-s, 0, c]])
    return (pos @ rot.T).astype(np.float32)


REST_ANGLES = np.array([[175, 0], [175, 0], [175, 0], [175, 0]], dtype=np.float64)  # arms hanging


def concept_keys(rng, n_concepts):
    """Each concept: 2 key poses of (theta, phi) per bone, far enough apart from the others."""
    out = []
    while len(out) < n_concepts:
        keys = np.stack([np.stack([rng.uniform(40, 150, 4), rng.uniform(-100, 100, 4)], -1) for _ in range(2)])
        keys[:, 0:2, 1] = -np.abs(keys[:, 0:2, 1])  # right arm towards the right
        keys[:, 2:4, 1] = np.abs(keys[:, 2:4, 1])
        if all(np.abs(keys - o).mean() > 25 for o in out):
            out.append(keys)
    return out


def interpolate_keys(keys: np.ndarray, times: np.ndarray, n: int) -> np.ndarray:
    """(K, 4, 2) key angles at frame times (K,) -> (n, 4, 2), smoothstep between keys."""
    f = np.arange(n, dtype=np.float64)
    out = np.empty((n,) + keys.shape[1:])
    seg = np.clip(np.searchsorted(times, f, side="right") - 1, 0, len(times) - 2)
    u = np.clip((f - times[seg]) / (times[seg + 1] - times[seg]), 0, 1)
    u = (u * u * (3 - 2 * u))[:, None, None]
    out[:] = keys[seg] * (1 - u) + keys[seg + 1] * u
    return out


def imagistic_motion(rng, keys, n):
    jitter = rng.normal(0, 5, keys.shape)
    k = np.concatenate([REST_ANGLES[None], keys + jitter, REST_ANGLES[None]])
    inner = np.sort(rng.uniform(0.25, 0.75, 2)) * (n - 1)
    times = np.array([0.0, inner[0], inner[1], n - 1.0])
    return interpolate_keys(k, times, n)


def beat_motion(rng, n, strokes):
    base = np.array([[165, -10], [100, -20], [165, 10], [100, 20]], dtype=np.float64) + rng.normal(0, 4, (4, 2))
    f = np.arange(n) / max(n - 1, 1)
    amp = rng.uniform(18, 30)
    wave = np.abs(np.sin(np.pi * strokes * f)) * amp
    ang = np.repeat(base[None], n, axis=0)
    ang[:, 1, 0] -= wave
    ang[:, 3, 0] -= wave * rng.uniform(0.3, 1.0)
    return ang


NO_GESTURE_POSES = [
    np.array([[175, 0], [175, 0], [175, 0], [175, 0]], dtype=np.float64),  # hanging
    np.array([[160, -10], [95, 20], [160, 10], [95, -20]], dtype=np.float64),  # hands together in front
    np.array([[150, -60], [120, 60], [175, 0], [175, 0]], dtype=np.float64),  # right hand on the belly
]


def no_gesture_motion(rng, n):
    a, b = rng.choice(len(NO_GESTURE_POSES), 2)
    keys = np.stack([NO_GESTURE_POSES[a], NO_GESTURE_POSES[b]]) + rng.normal(0, 2, (2, 4, 2))
    return interpolate_keys(keys, np.array([0.0, n - 1.0]), n)


def concept_names(n):
    """The named concepts first; beyond them, numbered ones with their own made-up words."""
    names = list(CONCEPT_WORDS)[:n]
    for i in range(len(names), n):
        CONCEPT_WORDS.setdefault(f"concept{i}", (f"word{i}a", f"word{i}b"))
        names.append(f"concept{i}")
    return names


def word_embedding(word: str, dim: int = 32) -> np.ndarray:
    """A fixed random unit vector per lower-cased word (a context-free stand-in for the text encoder)."""
    rng = np.random.default_rng(zlib.crc32(word.lower().encode()))
    v = rng.normal(size=dim)
    return (v / np.linalg.norm(v)).astype(np.float32)


def hash_embed(words) -> np.ndarray:
    return np.stack([word_embedding(w) for w in words]) if len(words) else np.zeros((0, 32), np.float32)


def make_corpus_data(seed=0, segments=12, per_segment=9, n_concepts=6, missing_every=0,
                     proportions=None) -> CorpusData:
    """Segments of back-to-back gestures: an equal number of each type per segment, shuffled, or types drawn
    with `proportions` (Imagistic, Beat, No-Gesture) when given."""
    rng = np.random.default_rng(seed)
    concepts = concept_names(n_concepts)
    keys = dict(zip(concepts, concept_keys(rng, n_concepts)))
    data = CorpusData()
    g_index = 0
    for s in range(segments):
        sid = f"talk{s // 4}_{s % 4}"
        frames, words, gestures = [], [], []
        t0 = 10.0 * s
        cursor = 0
        if proportions is None:
            types = rng.permutation(["Imagistic", "Beat", "No-Gesture"] * (per_segment // 3))
        else:
            types = rng.choice(["Imagistic", "Beat", "No-Gesture"], size=per_segment, p=proportions)
        for typ in types:
            n = int(rng.integers(25, 60))
            yaw = rng.normal(0, 8)
            concept, rep = "", ()
            if typ == "Imagistic":
                concept = str(rng.choice(concepts))
                ang = imagistic_motion(rng, keys[concept], n)
                rep = (str(rng.choice(CONCEPT_WORDS[concept])),)
            elif typ == "Beat":
                ang = beat_motion(rng, n, int(rng.integers(2, 5)))
            else:
                ang = no_gesture_motion(rng, n)
            frames.append(pose_arms(ang, yaw))
            start, end = t0 + cursor / FPS, t0 + (cursor + n) / FPS
            # words spread over the gesture; the representative word in the middle
            k = int(rng.integers(2, 5))
            w = [str(rng.choice(FILLER)) for _ in range(k)]
            if rep:
                w[k // 2] = rep[0]
            edges = np.linspace(start, end, k + 1)
            words += [WordTiming(x, float(a), float(b)) for x, a, b in zip(w, edges[:-1], edges[1:])]
            gestures.append(GestureAnnotation(segment=sid, start=start, end=end, type=str(typ), words=rep,
                                              id=f"g{g_index:05d}", concept=concept, source="ground_truth"))
            g_index += 1
            cursor += n
        pos = np.concatenate(frames)
        if missing_every:
            pos[::missing_every, 7] = np.nan  # a flickering left wrist
        seg = Segment(id=sid, video=f"talk{s // 4}", speaker=f"spk{s // 4}", start=t0, end=t0 + cursor / FPS,
                      words=tuple(words))
        data.segments.append(seg)
        data.poses[sid] = {"3d": PoseSequence(pos, FPS, "canonical", "root_rel_m", start=t0)}
        data.gestures += gestures
    return data


def write_test_corpus(path: Path, data: CorpusData) -> Path:
    with artifact_writer(path, "synth-test") as w:
        write_corpus(w, data)
    return Path(path)
