"""The `tgt` commands: `tgt <command> [key=value ...]` with hydra overrides (the entry point, its signal handlers
and its one-line errors are tgt_dataset/cli.py).

Hydra stops here: each command's handler receives a plain, fully resolved dict, builds its frozen options from
it (tgt_dataset/params.build_params) and calls stage functions with plain typed parameters. Configs live in the
top-level `configs/` folder, one primary config per command; their workspace defaults are `${ws:<kind>}`
(tgt_dataset/workspace.LAYOUT)."""

from __future__ import annotations

import importlib
import logging
import re
import warnings
from contextlib import contextmanager
from pathlib import Path

from .errors import TgtError
from .interrupts import raise_if_signalled
from .workspace import LAYOUT, work_dir
from .write_errors import writes_to

CONFIG_DIR = Path(__file__).resolve().parent.parent / "configs"

# name -> (handler "module:function", config name, one-line help, positional key or None)
COMMANDS: dict[str, tuple[str, str, str, str | None]] = {
    "synth": ("tgt_dataset.synth.stage:synth_command", "synth",
              "make the embedded synthetic TED-like corpus (video poses, audio, words, MTurk CSV, pickles, truth)", None),
    "tts": ("tgt_dataset.speech.stage:tts_command", "tts", "text to speech: a WAV and its per-word timings", None),
    "ingest": ("tgt_dataset.ingest.stage:ingest_command", "ingest",
               "turn a source (openpose, yoon, ted_gesture_type, kinect, bvh, h36m, word timings, synth) into a corpus", None),
    "validate": ("tgt_dataset.validate:validate_command", "validate", "check any artifact and list every problem", "path"),
    "laban": ("tgt_dataset.motion.stage:laban_command", "laban", "3D motion (Kinect CSV or corpus segment) to a Labanotation score", None),
    "train lifter": ("tgt_dataset.lifting.stage:train_lifter_command", "train_lifter", "train the 2D-to-3D lifter on projected 3D motion", None),
    "lift": ("tgt_dataset.lifting.stage:lift_command", "lift", "lift a corpus's 2D poses to 3D", None),
    "eval lifter": ("tgt_dataset.lifting.stage:eval_lifter_command", "eval_lifter", "MPJPE / P-MPJPE of a lifter in mm", None),
    "annotate export": ("annotation.stage:export_command", "annotate_export", "make an MTurk batch (HIT page + input CSV)", None),
    "annotate import": ("annotation.stage:import_command", "annotate_import", "read MTurk results and filter workers", None),
    "annotate aggregate": ("annotation.stage:aggregate_command", "annotate_aggregate",
                           "consensus gestures (majority, Dawid-Skene) and agreement", None),
    "qa annotations": ("annotation.qa:qa_annotations_command", "qa_annotations", "rerun recording of a segment's annotations", None),
    "train classifier": ("training.stage:train_classifier_command", "train_classifier", "train the per-word gesture-type classifier", None),
    "train word-selector": ("training.stage:train_word_selector_command", "train_word_selector", "train the imagistic word selector", None),
    "predict classifier": ("training.stage:predict_command", "predict_classifier", "per-word gesture types for a text", None),
    "eval classifier": ("training.stage:eval_classifier_command", "eval_classifier", "classifier metrics beside baselines and ablations", None),
    "build-libraries": ("library_build.stage:build_libraries_command", "build_libraries", "build the imagistic, beat and no-gesture libraries", None),
    "qa library": ("library_build.qa:qa_library_command", "qa_library", "rerun recording to browse a library", None),
    "generate": ("library_build.generate_stage:generate_command", "generate", "text (or speech) to co-speech gestures", None),
    "train baseline": ("evaluation.baseline_stage:train_baseline_command", "train_baseline",
                       "train a comparison system of the paper: name=yoon2019 (text) or gesticulator (speech + text)", None),
    "train fgd-ae": ("evaluation.stage:train_fgd_ae_command", "train_fgd_ae", "train the motion autoencoder for FGD", None),
    "eval motion": ("evaluation.stage:eval_motion_command", "eval_motion", "GENEA-style numerical evaluation of gestures", None),
    "study export": ("evaluation.study.stage:export_command", "study_export",
                     "a perceptual rating study for MTurk (parallel sliders or pairwise A/B; blinded videos, key)", None),
    "study simulate": ("evaluation.study.stage:simulate_command", "study_simulate",
                       "answer a study with simulated raters (known truth; MTurk results CSV)", None),
    "study import": ("evaluation.study.stage:import_command", "study_import",
                     "read a study's MTurk results: worker filters, attention checks, every exclusion", None),
    "study analyze": ("evaluation.study.stage:analyze_command", "study_analyze",
                      "medians + bootstrap CIs, Wilcoxon/Holm or binomial tests, plots, report, ranking", None),
    "export beat": ("tgt_dataset.export.beat_stage:export_beat_command", "export_beat",
                    "a corpus's segments as BEAT takes (BVH, WAV, TextGrid, semantic labels)", None),
    "release": ("tgt_dataset.release.stage:release_command", "release", "make an immutable versioned dataset release", None),
    "release verify": ("tgt_dataset.release.stage:verify_command", "release_verify", "check a release's checksums", None),
    "demo": ("tgt_dataset.demo:demo_command", "demo", "run the whole pipeline on the embedded synthetic corpus", None),
}


def usage() -> str:
    cmds = COMMANDS
    width = max(len(n) for n in cmds)
    lines = ["usage: tgt <command> [key=value ...] [--cfg job]", "",
             "Every command shares a workspace: work=<dir> (default ./tgt-work). Overrides are hydra's key=value.",
             "", "commands:"]
    lines += [f"  {n.ljust(width)}  {spec[2]}" for n, spec in cmds.items()]
    lines += ["", "tgt <command> --help shows a command's options with their defaults."]
    return "\n".join(lines)


def split_argv(argv: list[str]) -> tuple[str, list[str], bool, bool]:
    """-> (command, overrides, print_config, show_help)."""
    words = []
    for tok in argv:
        if "=" in tok or tok.startswith("-"):
            break
        words.append(tok)
    cmds = COMMANDS
    command = None
    for n in (2, 1):
        cand = " ".join(words[:n])
        if len(words) >= n and cand in cmds:
            command = cand
            break
    if command is None:
        if not words:
            raise TgtError("no command given; run `tgt --help` for the list")
        raise TgtError(f"unknown command {' '.join(words)!r}; run `tgt --help` for the list")
    rest = argv[len(command.split()):]
    positional_key = cmds[command][3]
    overrides, print_cfg, show_help = [], False, False
    i = 0
    while i < len(rest):
        tok = rest[i]
        if tok in ("-h", "--help"):
            show_help = True
        elif tok == "--cfg":
            print_cfg = True
            if i + 1 < len(rest) and rest[i + 1] in ("job", "all"):
                i += 1
        elif tok.startswith("-"):
            raise TgtError(f"unknown option {tok!r}; overrides are key=value")
        elif "=" in tok:
            overrides.append(as_typed(tok))
        elif positional_key:
            overrides.append(as_typed(f"{positional_key}={tok}"))
        else:
            raise TgtError(f"unexpected argument {tok!r}; overrides are key=value")
        i += 1
    return command, overrides, print_cfg, show_help


def workspace_defaults_shown(text: str) -> str:
    """--help shows a workspace default as the folder it is, `${work}/corpus3d`, not as `${ws:lifted}`."""
    return re.sub(r"\$\{ws:(\w+)\}", lambda m: "${work}/" + LAYOUT[m[1]], text)


def _parses_as_one_value(override: str) -> bool:
    from hydra.core.override_parser.overrides_parser import OverridesParser
    try:
        parsed = OverridesParser.create().parse_override(override)
    except Exception:  # hydra raises its own and antlr's errors for text outside its grammar
        return False
    return not parsed.is_sweep_override()


def as_typed(override: str) -> str:
    """`key=value` as a person types it -> an override hydra reads as that one value.

    Hydra's grammar reads `text=Hello, world.` as a sweep over two values and refuses `out=my talks (2)`,
    `it's` or non-ASCII letters unless quoted; tgt never sweeps, so a value that is not one hydra value on its
    own is quoted whole. Lists (`[a,b]`), dicts, numbers, booleans and already-quoted values are left to hydra."""
    key, _, value = override.partition("=")
    if not value or value[0] in "[{" or _parses_as_one_value(override):
        return override
    # inside hydra's quotes only a quote, and backslashes right before one, need escaping
    escaped = re.sub(r"(\\*)'", lambda m: m.group(1) * 2 + "\\'", value)
    escaped = re.sub(r"(\\+)$", lambda m: m.group(1) * 2, escaped)
    return f"{key}='{escaped}'"


def _workspace_folder(kind: str, *, _root_) -> str:
    """`${ws:<kind>}` in a config: that folder of the config's own workspace (workspace.LAYOUT)."""
    return work_dir(_root_.work, kind)


def compose(config_name: str, overrides: list[str]):
    """Hydra compose -> the OmegaConf config (interpolations not yet resolved)."""
    from hydra import compose as hydra_compose, initialize_config_dir
    from hydra.core.global_hydra import GlobalHydra
    from omegaconf import OmegaConf

    OmegaConf.register_new_resolver("ws", _workspace_folder, replace=True)
    GlobalHydra.instance().clear()
    with initialize_config_dir(config_dir=str(CONFIG_DIR), version_base=None):
        return hydra_compose(config_name=config_name, overrides=overrides)


def compose_config(config_name: str, overrides: list[str]) -> dict:
    """Hydra compose -> plain dict (resolved; mandatory values checked)."""
    from omegaconf import OmegaConf

    return OmegaConf.to_container(compose(config_name, overrides), resolve=True, throw_on_missing=True)


def handler_of(command: str):
    """The command's handler function; its module is imported on first use (a command loads only its stage)."""
    module, func = COMMANDS[command][0].split(":")
    return getattr(importlib.import_module(module), func)


def run(argv: list[str]) -> int:
    if not argv or argv[0] in ("-h", "--help", "help"):
        print(usage())
        return 0
    command, overrides, print_cfg, show_help = split_argv(argv)
    _, config_name, help_line, _ = COMMANDS[command]
    if show_help or print_cfg:
        from omegaconf import OmegaConf
        cfg = compose(config_name, overrides)
        if show_help:
            print(f"tgt {command}: {help_line}\n\noptions (key: default):")
            print(workspace_defaults_shown(OmegaConf.to_yaml(cfg)), end="")
        else:
            print(OmegaConf.to_yaml(cfg, resolve=True), end="")
        return 0
    cfg = compose_config(config_name, overrides)
    logging.basicConfig(level=getattr(logging, str(cfg.get("log_level", "INFO")).upper(), logging.INFO),
                        format="%(levelname).1s %(name)s: %(message)s")
    # a write error the stage did not name itself (a WAV, a table, in this process or a worker): its out=
    handler = handler_of(command)
    raise_if_signalled()  # a signal during the imports above that a library caught and went on from
    with numeric_warnings_logged(), writes_to(_output_of(cfg)):
        handler(cfg)
    return 0


def _output_of(cfg: dict) -> str:
    """What the command writes, to name in a write error whose file the OS did not name."""
    for key in ("out", "output", "work"):
        if cfg.get(key) not in (None, ""):
            return str(cfg[key])
    return "the output"


@contextmanager
def numeric_warnings_logged():
    """numpy's RuntimeWarnings (a mean of an empty slice on a one-frame clip, 0/0 in a ratio) go to the debug
    log, one line each, instead of the console: the stages turn such values into NaN on purpose and report
    them. `log_level=DEBUG` shows them; other warnings still reach the console."""
    numeric = logging.getLogger("tgt.numeric_warnings")
    shown = warnings.showwarning

    def show(message, category, filename, lineno, file=None, line=None):
        if issubclass(category, RuntimeWarning):
            numeric.debug("%s:%d: %s", filename, lineno, message)
        else:
            shown(message, category, filename, lineno, file, line)

    with warnings.catch_warnings():
        warnings.showwarning = show
        yield
