"""`preset=default|paper` for the stages before and after `generate` (`generate` itself: library_build/generate.py).

A preset fills only the keys the user did not give: each key it controls is null in the stage's YAML ("null: the
preset's"), and `resolve(command, cfg)` replaces the nulls with the preset's values before the options are built.
The handler records the resolved dict in `_stage.json`, so every choice a preset made is visible in the artifact.

`paper` is the run the paper (../shared/paper/type-specific-gesture-libraries.tex) and its authors' release
(../shared/docs/algorithms.md) describe; `default` is this project's choices (each measured in docs/decisions/).
docs/reproducing.md lists every paper choice, and where we still differ."""

from __future__ import annotations

import copy

from .errors import TgtError

PRESET_NAMES = ("default", "paper")


def is_robot_study(systems) -> bool:
    """The paper's robot study (Fig. 6/7): ours against the robot baseline, nothing else."""
    if isinstance(systems, str):  # `systems=[ours,robot]` from the command line
        systems = [v for v in systems.strip("[]").split(",") if v.strip()]
    names = {str(s).split(":")[0].split("=")[0].strip() for s in systems}
    return "robot" in names and len(names) == 2 and bool(names & {"ours", "ours_paper"})


def _study_figure(cfg: dict) -> str:
    """The paper drew its robot study (ours against the robot baseline) on the robot; every other on the avatar."""
    return "robot" if is_robot_study(cfg.get("systems") or []) else "avatar"


def _study_audio(cfg: dict) -> bool:
    """The paper played human-likeness muted, appropriateness with speech."""
    return cfg.get("question") != "human_likeness"


# command -> preset -> {dotted key: value, or a function of the config}; every key here is null in the YAML
PRESETS: dict[str, dict[str, dict]] = {
    "train lifter": {
        "default": {"model": "temporal", "residual": True, "xy_from_2d": True},
        # Martinez et al. 2017: one frame at a time, the network predicts the 3D itself, every joint from it
        "paper": {"model": "frame", "residual": False, "xy_from_2d": False},
    },
    "lift": {
        "default": {"smooth_3d": "whittaker"},
        "paper": {"smooth_3d": "none"},  # the authors' lifter had no temporal filter of its output
    },
    "train classifier": {
        "default": {"window": "auto", "calibration": "paper", "class_weights": "balanced"},
        # a fixed five-word window (not chosen on validation); no prior calibration, no class weighting
        "paper": {"window": 5, "calibration": "none", "class_weights": "none"},
    },
    "train word-selector": {
        "default": {"aligner": 1},
        "paper": {"aligner": 0},  # the authors' texts only, no aligner-form copies
    },
    "build-libraries": {
        "default": {"imagistic.k": None},  # None: the k of highest silhouette
        "paper": {"imagistic.k": 34},  # the authors' released library
    },
    "study export": {
        "default": {"segments": 8, "audio": True, "clip_s": None, "figure": "avatar"},
        # 30 clips of about 10 s; human-likeness muted; the robot study on the robot
        "paper": {"segments": 30, "audio": _study_audio, "clip_s": 10.0, "figure": _study_figure},
    },
    "study analyze": {
        "default": {"test": "wilcoxon_holm"},
        "paper": {"test": "anova_tukey"},  # one-way repeated-measures ANOVA + Tukey HSD
    },
}


def _get(cfg: dict, dotted: str):
    node = cfg
    for part in dotted.split("."):
        if not isinstance(node, dict) or part not in node:
            return None
        node = node[part]
    return node


def _set(cfg: dict, dotted: str, value) -> None:
    *parents, last = dotted.split(".")
    node = cfg
    for part in parents:
        if not isinstance(node.get(part), dict):
            node[part] = {}
        node = node[part]
    node[last] = value


def preset_values(command: str, name: str, cfg: dict | None = None) -> dict:
    """{dotted key: value} the preset `name` gives `command`'s keys (functions evaluated on `cfg`)."""
    table = PRESETS.get(command)
    if table is None:
        raise TgtError(f"{command}: has no presets")
    if name not in table:
        raise TgtError(f"{command}: unknown preset {name!r}; expected one of {', '.join(table)}")
    return {k: (v(cfg or {}) if callable(v) else v) for k, v in table[name].items()}


def resolve(command: str, cfg: dict) -> dict:
    """A copy of `cfg` whose preset keys left null (or absent) hold the preset's values; `preset` itself is
    recorded (absent: default). Keys the user gave are kept."""
    out = copy.deepcopy(dict(cfg))
    name = out.get("preset") or "default"
    out["preset"] = name
    for key, value in preset_values(command, name, out).items():
        if _get(out, key) is None:
            _set(out, key, value)
    return out
