"""`tgt generate`: text (or real speech) to co-speech gestures, written for robots and avatar tools."""

from __future__ import annotations

import logging
import time
from pathlib import Path

import numpy as np

from tgt_dataset.artifacts import artifact_writer
from tgt_dataset.errors import TgtError

from .generate import GeneratorConfig, Generator

log = logging.getLogger(__name__)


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
    gcfg = config_from(cfg)
    method = cfg["method"]
    gen = load_generator(cfg["libraries"], cfg["classifier"], cfg["word_selector"],
                         robot_library=cfg.get("robot_library"), encoder=cfg.get("encoder"),
                         device=_device(cfg["device"]), tts=None if cfg.get("audio") else cfg["tts"],
                         config=gcfg, methods=(method,))
    t1 = time.perf_counter()
    if cfg.get("audio"):
        if not cfg.get("words"):
            raise TgtError("audio=<wav> needs words=<timings file> (Gentle JSON, TextGrid, Google STT or tgt JSON)")
        audio, sr, words = read_speech(cfg["audio"], cfg["words"])
        motion = gen.generate(method=method, seed=int(cfg["seed"]), audio=audio, sample_rate=sr, words=words)
    else:
        if not cfg.get("text"):
            raise TgtError("give text=\"...\" (or audio=<wav> words=<timings>)")
        motion = gen.generate(cfg["text"], method=method, seed=int(cfg["seed"]))
    t2 = time.perf_counter()
    from .generate_outputs import write_outputs

    inputs = {k: cfg.get(k) for k in ("libraries", "classifier", "word_selector", "audio", "words")}
    with artifact_writer(cfg["out"], "generate", inputs=inputs, config=cfg, overwrite=cfg["overwrite"]) as w:
        files = write_outputs(w, motion, video=bool(cfg["video"]), recording=bool(cfg["recording"]))
    log.info("loaded models in %.0f ms; wrote %s", 1000 * (t1 - t0), ", ".join(files.values()))
    print(f"outputs in {cfg['out']}: " + ", ".join(sorted(files.values())))
    print(f"generated {motion.duration:.2f} s of motion for {len(motion.speech.words)} words in "
          f"{1000 * (t2 - t1):.0f} ms")


def config_from(cfg: dict) -> GeneratorConfig:
    """The generator settings of a command's config: `preset` (default | paper), then any of its keys given
    (blend, smooth_sigma, rest_frames, window, sample; null keeps the preset's value)."""
    keys = {"blend": int, "smooth_sigma": float, "rest_frames": int, "window": int, "sample": str, "join": str,
            "rest_pause_s": float, "torso_sigma": float, "no_gesture": str, "beat_shorten": str,
            "beat_max_speedup": float}
    over = {k: f(cfg[k]) for k, f in keys.items() if cfg.get(k) not in (None, "", "null", "auto")}
    return GeneratorConfig.preset_config(str(cfg.get("preset") or "default"), fps=float(cfg.get("fps", 25)), **over)


def _device(spec: str) -> str:
    from tgt_dataset.text.encoder import resolve_device

    return resolve_device(spec)
