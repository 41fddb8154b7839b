"""One config boundary: every command's YAML composes and builds its parameter dataclass, the YAML's defaults
are the dataclass's (they cannot drift apart), an unknown key is refused with the accepted ones listed, and the
workspace's folders are named once (workspace.LAYOUT)."""

import importlib
import re
from dataclasses import MISSING, fields, is_dataclass

import pytest
from omegaconf import OmegaConf

from tgt_dataset.cli import COMMANDS, compose, compose_config, workspace_defaults_shown
from tgt_dataset.errors import TgtError
from tgt_dataset.params import build_params
from tgt_dataset.workspace import LAYOUT

OPTIONS = {  # command -> the frozen dataclass its handler builds from the config
    "synth": "tgt_dataset.synth.stage:SynthOptions",
    "tts": "tgt_dataset.speech.stage:TTSOptions",
    "ingest": "tgt_dataset.ingest.stage:IngestOptions",
    "validate": "tgt_dataset.validate:ValidateOptions",
    "laban": "tgt_dataset.motion.stage:LabanOptions",
    "train lifter": "tgt_dataset.lifting.stage:TrainLifterOptions",
    "lift": "tgt_dataset.lifting.stage:LiftOptions",
    "eval lifter": "tgt_dataset.lifting.stage:EvalLifterOptions",
    "annotate export": "annotation.stage:ExportOptions",
    "annotate import": "annotation.stage:ImportOptions",
    "annotate aggregate": "annotation.stage:AggregateOptions",
    "qa annotations": "annotation.qa:QAOptions",
    "train classifier": "training.stage:ClassifierOptions",
    "train word-selector": "training.stage:SelectorOptions",
    "predict classifier": "training.stage:PredictOptions",
    "eval classifier": "training.stage:EvalClassifierOptions",
    "build-libraries": "library_build.stage:BuildLibrariesOptions",
    "qa library": "library_build.qa:QALibraryOptions",
    "generate": "library_build.generate_stage:GenerateOptions",
    "train baseline": "evaluation.baseline_stage:BaselineOptions",
    "train fgd-ae": "evaluation.stage:FGDOptions",
    "eval motion": "evaluation.stage:EvalMotionOptions",
    "study export": "evaluation.study.stage:StudyExportOptions",
    "study simulate": "evaluation.study.stage:SimulateOptions",
    "study import": "evaluation.study.stage:StudyImportOptions",
    "study analyze": "evaluation.study.stage:AnalyzeOptions",
    "release": "tgt_dataset.release.stage:ReleaseOptions",
    "release verify": "tgt_dataset.release.stage:VerifyOptions",
    "export beat": "tgt_dataset.export.beat_stage:ExportBeatOptions",
    "demo": "tgt_dataset.demo:DemoOptions",
}
MANDATORY = {  # values for the `???` keys
    "tts": ["text=hi"], "validate": ["path=/p"], "ingest": ["source=openpose", "input=/p"],
    "laban": ["input=/p", "output=/q"], "predict classifier": ["text=hi"], "study simulate": ["truth={a: 1}"],
    "release": ["version=1.0.0"], "release verify": ["path=/p"],
    "train baseline": ["name=yoon2019"],
}
# Fields a direct caller may set that the YAML leaves out (the recorded configs, and so the artifacts' bytes,
# stay as they were); each is overridden or fixed by the stage.
HIDDEN = {
    "annotate aggregate": {"consensus.grid_hz"},
    "build-libraries": {"beat.window", "beat.sigma", "beat.edge_guard", "imagistic.seed"},
    "train classifier": {"split.sizes"},
}


def options(command):
    module, name = OPTIONS[command].split(":")
    return getattr(importlib.import_module(module), name)


def field_default(f):
    return f.default_factory() if f.default_factory is not MISSING else f.default


def derived(value) -> bool:
    """An interpolation (`${...}`, e.g. a folder of the workspace) or a mandatory `???`."""
    return isinstance(value, str) and ("${" in value or value == "???")


def drift(raw: dict, built, base, prefix: str = "") -> list[str]:
    """Where the YAML (raw, unresolved) and the dataclass defaults disagree; `built` is the dataclass built
    from the YAML, `base` the default instance of a nested group (None at the top: the field defaults)."""
    problems = []
    by_name = {f.name: f for f in fields(built)}
    for f in by_name.values():
        if f.name not in raw:
            problems.append(f"{prefix}{f.name}: not in the YAML")
    for key, value in raw.items():
        f = by_name.get(key)
        if f is None:
            problems.append(f"{prefix}{key}: in the YAML, not a field of {type(built).__name__}")
            continue
        default = getattr(base, key) if base is not None else field_default(f)
        mine = getattr(built, key)
        if derived(value) or (isinstance(value, list) and any(derived(v) for v in value)):
            if default is not MISSING:
                problems.append(f"{prefix}{key}: the YAML derives it ({value}), the dataclass has a default")
        elif default is MISSING:
            problems.append(f"{prefix}{key}: YAML default {value!r}, the dataclass none")
        elif is_dataclass(mine) and isinstance(value, dict):
            problems += drift(value, mine, default, f"{prefix}{key}.")
        elif mine != default:
            problems.append(f"{prefix}{key}: YAML {mine!r}, dataclass {default!r}")
    return problems


def test_every_command_has_its_options():
    assert sorted(OPTIONS) == sorted(COMMANDS)


@pytest.mark.parametrize("command", list(COMMANDS))
def test_yaml_defaults_are_the_dataclass_defaults(command):
    config = COMMANDS[command][1]
    overrides = MANDATORY.get(command, [])
    raw = OmegaConf.to_container(compose(config, []), resolve=False)  # as written: `???` and `${...}` kept
    built = build_params(options(command), compose_config(config, overrides), command)
    problems = [p for p in drift(raw, built, None)
                if not (p.endswith("not in the YAML") and p.split(":")[0] in HIDDEN.get(command, ()))]
    assert problems == []


@pytest.mark.parametrize("command", list(COMMANDS))
def test_unknown_key_is_refused_with_the_accepted_ones(command):
    cfg = compose_config(COMMANDS[command][1], MANDATORY.get(command, []))
    cls = options(command)
    some = next(f.name for f in fields(cls) if f.name not in ("work", "overwrite"))
    with pytest.raises(TgtError, match=rf"^{command}: unknown option\(s\) no_such_key; accepted: .*\b{some}\b"):
        build_params(cls, dict(cfg, no_such_key=1), command)


def test_a_default_changed_in_one_place_is_caught():
    """What the test above reports when a YAML default and the dataclass disagree."""
    from tgt_dataset.lifting.stage import LiftOptions

    raw = OmegaConf.to_container(compose("lift", []), resolve=False)
    raw["max_gap"] = 13
    built = build_params(LiftOptions, compose_config("lift", ["max_gap=13"]), "lift")
    assert drift(raw, built, None) == ["max_gap: YAML 13, dataclass 12"]


def test_nested_groups_are_built_and_checked():
    cfg = compose_config("train_lifter", [])
    o = build_params(options("train lifter"), dict(cfg, cameras=dict(cfg["cameras"], yaw_deg=[-5, 5])), "train lifter")
    assert o.cameras.yaw_deg == (-5.0, 5.0) and o.cameras.roll_deg == (-3.0, 3.0)
    with pytest.raises(TgtError, match=r"unknown option\(s\) cameras\.zoom; accepted: cameras\.distance_m"):
        build_params(options("train lifter"), dict(cfg, cameras={"zoom": [1, 2]}), "train lifter")
    with pytest.raises(TgtError, match=r"train lifter: cameras\.yaw_deg must be a list of 2 values"):
        build_params(options("train lifter"), dict(cfg, cameras={"yaw_deg": [1]}), "train lifter")


def test_values_are_converted_from_the_annotations():
    cls = options("lift")
    base = {"corpus": "c", "lifter": "l", "out": "o"}
    o = build_params(cls, dict(base, kinect="false", max_gap="7", xy_from_2d=None, resume=True), "lift")
    assert o.kinect is False and o.max_gap == 7 and o.xy_from_2d is None and o.resume is True
    assert build_params(cls, dict(base, resume="auto"), "lift").resume == "auto"
    for bad, message in (({"max_gap": 2.5}, "max_gap must be a whole number"), ({"kinect": "maybe"}, "kinect must be"),
                         ({"stream": None}, "stream must be text, got null")):
        with pytest.raises(TgtError, match=message):
            build_params(cls, dict(base, **bad), "lift")
    with pytest.raises(TgtError, match="lift: missing option.*corpus"):
        build_params(cls, {"lifter": "l", "out": "o"}, "lift")


def leaves(d):
    for v in d.values():
        if isinstance(v, dict):
            yield from leaves(v)
        elif isinstance(v, list):
            yield from (x for x in v if not isinstance(x, (dict, list)))
        else:
            yield v


@pytest.mark.parametrize("command", list(COMMANDS))
def test_workspace_folders_are_named_once(command):
    """Defaults inside the workspace come from workspace.LAYOUT (`${ws:<kind>}`), never `${work}/<folder>`."""
    raw = OmegaConf.to_container(compose(COMMANDS[command][1], []), resolve=False)
    text = [v for v in leaves(raw) if isinstance(v, str)]
    assert not [v for v in text if "${work}" in v]
    assert {k for v in text for k in re.findall(r"\$\{ws:(\w+)\}", v)} <= set(LAYOUT)


def test_workspace_defaults_resolve_as_before(tmp_path):
    assert compose_config("lift", [])["out"] == "./tgt-work/corpus3d"
    cfg = compose_config("train_lifter", [f"work={tmp_path}"])
    assert cfg["data"] == [f"{tmp_path}/synth/corpus"] and cfg["out"] == f"{tmp_path}/models/lifter"
    assert workspace_defaults_shown("out: ${ws:lifted}\n") == "out: ${work}/corpus3d\n"  # what --help shows
