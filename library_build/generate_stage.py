"""`tgt generate`: text (or real speech) to co-speech gestures, written for robots and avatar tools."""

from __future__ import annotations

import logging
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from tgt_dataset.artifacts import artifact_writer, check_can_write
from tgt_dataset.errors import TgtError
from tgt_dataset.params import Common, build_params

from .generate import GeneratorConfig, Generator

log = logging.getLogger(__name__)


@dataclass(frozen=True, kw_only=True)
class GeneratorOptions(Common):
    """The generator's inputs and settings that `tgt generate`, `tgt eval motion` and `tgt study export` share:
    `preset`, then any setting given (null keeps the preset's; configs/generate.yaml says what each is)."""

    libraries: str
    classifier: str
    word_selector: str
    robot_library: str | None = None
    encoder: str | None = None
    preset: str = "default"
    blend: int | None = None
    join: str | None = None
    smooth_sigma: float | None = None
    window: int | None = None
    sample: str | None = None
    rest_pause_s: float | None = None
    fps: float = 25.0


@dataclass(frozen=True, kw_only=True)
class MotionOptions(GeneratorOptions):
    """... and the settings `tgt generate` and `tgt eval motion` also share."""

    torso_sigma: float | None = None
    no_gesture: str | None = None
    beat_shorten: str | None = None
    beat_max_speedup: float | None = None


@dataclass(frozen=True, kw_only=True)
class GenerateOptions(MotionOptions):
    """configs/generate.yaml."""

    out: str
    text: str | None = None
    audio: str | None = None
    words: str | None = None
    method: str = "ours"
    tts: str = "espeak"
    rest_frames: int | None = 12
    video: bool = True
    recording: bool = True


def default_robot_library() -> Path | None:
    """The gestureBot library in ../shared/realdata beside the checkout, when present."""
    p = Path(__file__).resolve().parents[1].parent / "shared" / "realdata" / "robot_library"
    return p if (p / "tag_lab_word.txt").is_file() else None


def load_generator(libraries, classifier=None, word_selector=None, *, robot_library=None, encoder=None,
                   device: str = "cpu", tts: str | None = "espeak", config: GeneratorConfig = GeneratorConfig(),
                   methods=("ours",)) -> Generator:
    """Load everything once (libraries, text models, TTS, robot library) for repeated `generate` calls."""
    from tgt_dataset.text.encoder import encode_word_lists, load_text_encoder

    from .library import load_libraries

    from .library import read_manifest

    # One encoder for everything: the one asked for, else the one the imagistic library was built with.
    encoder = encoder or read_manifest(libraries).get("encoder")
    enc = None

    def embed_sentence(words):
        nonlocal enc
        enc = enc or load_text_encoder(encoder, device)
        return encode_word_lists([list(words)], enc)[0]

    libs = load_libraries(libraries, embed=embed_sentence)
    clf = sel = None
    if "ours" in methods:
        from tgt_dataset.text.model_folder import load_classifier, load_word_selector

        if not classifier or not Path(classifier).exists():
            raise TgtError(f"classifier {classifier}: no model folder (train one with `tgt train classifier`)")
        clf = load_classifier(classifier, device=device)
        if word_selector and Path(word_selector).exists():
            sel = load_word_selector(word_selector, device=device)
        else:
            log.warning("no word selector at %s: imagistic spans use their first word", word_selector)
    robot = None
    if "robot" in methods:
        from .robot import RobotBaseline

        lib = robot_library or default_robot_library()
        if lib is None:
            raise TgtError("method=robot needs robot_library=<gestureBot folder with tag_lab_word.txt>")

        def embed_alone(words):
            nonlocal enc
            enc = enc or load_text_encoder(encoder, device)
            return np.stack([v[0] for v in encode_word_lists([[w] for w in words], enc)])

        robot = RobotBaseline(lib, embed_alone, fps=config.fps)
    shared = None
    if clf is not None:
        from .shared_pass import SharedTextPass

        enc = enc or load_text_encoder(encoder, device)
        shared = SharedTextPass.maybe(clf, sel, enc)
        log.info("text models: %s", "one shared encoder pass per utterance" if shared else "separate passes")
    speech = None
    if tts:
        from tgt_dataset.speech.tts import get_tts

        speech = get_tts(tts)
    gen = Generator(libs, clf, sel, speech, config, robot=robot)
    gen.shared_encoder = shared
    return gen


def read_speech(audio, words):
    """Real speech: a WAV (any rate, mono or first channel) and a word-timing file (any format ingest knows)."""
    import soundfile as sf

    from tgt_dataset.errors import InputError

    from tgt_dataset.ingest.audio import check_decoded_size

    check_decoded_size(audio)  # a compressed file that decodes too far is refused from its header
    try:
        data, sr = sf.read(str(audio), dtype="float32", always_2d=True)
    except Exception as e:  # soundfile raises its own error types
        raise InputError(audio, f"not a readable audio file ({e})")
    timings = read_word_file(words)
    return data[:, 0], int(sr), timings


def read_word_file(path):
    """Any word-timing format ingest reads (Gentle, TextGrid, Google STT, Yoon frames, tgt JSON)."""
    from tgt_dataset.ingest.words import read_word_file as read_any

    return list(read_any(path).words)


def generate_command(cfg: dict) -> None:
    t0 = time.perf_counter()
    o = build_params(GenerateOptions, cfg, "generate")
    method = o.method
    inputs = {k: getattr(o, k) for k in ("libraries", "classifier", "word_selector", "audio", "words")}
    check_can_write(o.out, o.overwrite, inputs)  # before the models load, not after
    gen = load_generator(o.libraries, o.classifier, o.word_selector, robot_library=o.robot_library,
                         encoder=o.encoder, device=_device(o.device), tts=None if o.audio else o.tts,
                         config=config_from(o), methods=(method,))
    t1 = time.perf_counter()
    if o.audio:
        if not o.words:
            raise TgtError("audio=<wav> needs words=<timings file> (Gentle JSON, TextGrid, Google STT or tgt JSON)")
        audio, sr, words = read_speech(o.audio, o.words)
        motion = gen.generate(method=method, seed=o.seed, audio=audio, sample_rate=sr, words=words)
    else:
        if not o.text:
            raise TgtError("give text=\"...\" (or audio=<wav> words=<timings>)")
        motion = gen.generate(o.text, method=method, seed=o.seed)
    t2 = time.perf_counter()
    from .generate_outputs import write_outputs
    from .motion_stats import compare
    from .motion_stats import line as stats_line

    stats = _library_motion_stats(o.libraries)
    against = compare(motion.positions, motion.fps, stats) if stats else None
    with artifact_writer(o.out, "generate", inputs=inputs, config=resolved_config(cfg, gen.cfg),
                         overwrite=o.overwrite) as w:
        files = write_outputs(w, motion, video=o.video, recording=o.recording)
        if against:
            w.write_json("motion_stats.json", against)
            files["motion_stats"] = "motion_stats.json"
    log.info("loaded models in %.0f ms; wrote %s", 1000 * (t1 - t0), ", ".join(files.values()))
    print(f"outputs in {o.out}: " + ", ".join(sorted(files.values())))
    if against:
        print(stats_line(against))
    print(f"generated {motion.duration:.2f} s of motion for {len(motion.speech.words)} words in "
          f"{1000 * (t2 - t1):.0f} ms")


def _library_motion_stats(libraries) -> dict:
    """The libraries' manifest's motion_stats ({} for libraries built before they were kept)."""
    import json

    from .library import MANIFEST

    try:
        return json.loads((Path(libraries) / MANIFEST).read_text()).get("motion_stats") or {}
    except (OSError, ValueError, TypeError):
        return {}


PRESET_KEYS = ("blend", "smooth_sigma", "rest_frames", "window", "sample", "join", "rest_pause_s", "torso_sigma",
               "no_gesture", "beat_shorten", "beat_max_speedup")


def config_from(o: GeneratorOptions) -> GeneratorConfig:
    """The generator settings of a command's options: `preset` (default | paper), then any of PRESET_KEYS the
    command has and is given (null keeps the preset's value)."""
    over = {k: getattr(o, k) for k in PRESET_KEYS if getattr(o, k, None) not in (None, "", "null", "auto")}
    return GeneratorConfig.preset_config(o.preset or "default", fps=o.fps, **over)


def resolved_config(cfg: dict, config: GeneratorConfig) -> dict:
    """`cfg` with its preset keys left null replaced by the generator's values (what `_stage.json` records)."""
    return {**cfg, **{k: getattr(config, k) for k in PRESET_KEYS
                      if k in cfg and cfg[k] in (None, "", "null", "auto") and hasattr(config, k)}}


def _device(spec: str) -> str:
    from tgt_dataset.text.encoder import resolve_device

    return resolve_device(spec)
