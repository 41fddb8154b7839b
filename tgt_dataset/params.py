"""The config boundary: a command's resolved config (a plain dict) -> its frozen parameter dataclass.

`build_params` is the one place that checks keys and converts values: nested groups become the nested
dataclasses of their fields, values are converted from the field annotations, unknown keys are an error that
lists the accepted ones. A handler called directly (not through the CLI, whose hydra config is strict) gets
the same check, and the defaults it is not given are the dataclass's, which tests/core/test_config_boundary.py
keeps equal to the YAML's."""

from __future__ import annotations

import types
import typing
from collections.abc import Mapping
from dataclasses import MISSING, dataclass, fields, is_dataclass
from pathlib import Path

from .errors import TgtError

TRUE, FALSE = ("true", "yes", "on", "1"), ("false", "no", "off", "0")


@dataclass(frozen=True, kw_only=True)
class Common:
    """The keys every command shares (configs/common.yaml); each command's options extend it."""

    work: str = "./tgt-work"  # the workspace (tgt_dataset/workspace.py names its folders)
    overwrite: bool = False
    seed: int = 0
    device: str = "auto"
    workers: int = 2
    log_level: str = "INFO"


def build_params(cls, values: Mapping | None, where: str):
    """`values` (a config dict, None = all defaults) -> `cls(...)`; `where` (the command) starts every error."""
    return _build(cls, values, where, "", None)


def values_of(cls, options) -> dict:
    """The values of `cls`'s fields in `options` (an instance of a class that extends `cls`)."""
    return {f.name: getattr(options, f.name) for f in fields(cls) if f.init}


def narrow(cls, options):
    """The `cls` of a command's options that extend it (a stage takes its own parameters, not the command's)."""
    return cls(**values_of(cls, options))


def _build(cls, values, where: str, prefix: str, base):
    """Missing keys come from `base` (the enclosing field's default instance) or else the class defaults."""
    if values is None:
        values = {}
    if not isinstance(values, Mapping):
        raise TgtError(f"{where}: {prefix[:-1]} must be a group of key: value options, got {values!r}")
    accepted = {f.name: f for f in fields(cls) if f.init}
    unknown = sorted(set(values) - set(accepted))
    if unknown:
        raise TgtError(f"{where}: unknown option(s) {', '.join(prefix + str(k) for k in unknown)}; accepted: "
                       f"{', '.join(prefix + k for k in sorted(accepted))}")
    hints = typing.get_type_hints(cls)
    kwargs, missing = {}, []
    for name, f in accepted.items():
        default = getattr(base, name) if base is not None else _default(f)
        if name in values:
            kwargs[name] = _convert(hints[name], values[name], where, prefix + name, default)
        elif default is not MISSING:
            kwargs[name] = default
        else:
            missing.append(prefix + name)
    if missing:
        raise TgtError(f"{where}: missing option(s) {', '.join(missing)}")
    return cls(**kwargs)


def _default(f):
    return f.default_factory() if f.default_factory is not MISSING else f.default


def _convert(tp, value, where: str, key: str, default=MISSING):
    origin, args = typing.get_origin(tp), typing.get_args(tp)
    if tp is typing.Any:
        return value
    if origin in (typing.Union, types.UnionType):
        return _convert_union(args, value, where, key, default)
    if value is None:
        raise TgtError(f"{where}: {key} must be {_describe(tp)}, got null")
    if is_dataclass(tp):
        if isinstance(value, tp):
            return value
        return _build(tp, value, where, key + ".", default if isinstance(default, tp) else None)
    if origin is typing.Literal:
        if value not in args:
            raise TgtError(f"{where}: {key} must be one of {', '.join(map(str, args))}, got {value!r}")
        return value
    try:
        return _scalar_or_container(tp, origin, args, value, where, key)
    except (TypeError, ValueError):
        raise TgtError(f"{where}: {key} must be {_describe(tp)}, got {value!r}") from None


def _convert_union(args, value, where: str, key: str, default):
    """None where the union allows it; else the first member the value already is, else the first that
    converts (`int | str`: 5 stays 5, "auto" stays "auto")."""
    members = [a for a in args if a is not type(None)]
    if value is None and len(members) < len(args):
        return None
    if len(members) == 1:
        return _convert(members[0], value, where, key, default)
    for m in members:
        if _is_exactly(value, m):
            return _convert(m, value, where, key, default)
    for m in members:
        try:
            return _convert(m, value, where, key, default)
        except TgtError:
            pass
    raise TgtError(f"{where}: {key} must be {' or '.join(_describe(m) for m in args)}, got {value!r}")


def _is_exactly(value, tp) -> bool:
    origin = typing.get_origin(tp) or tp
    if origin is int:
        return isinstance(value, int) and not isinstance(value, bool)
    return isinstance(origin, type) and isinstance(value, origin)


def _scalar_or_container(tp, origin, args, value, where: str, key: str):
    if tp is bool:
        return _bool(value)
    if tp in (int, float) and isinstance(value, bool):
        raise TypeError("a boolean is not a number")
    if tp is int:
        if isinstance(value, float) and not value.is_integer():
            raise ValueError("not a whole number")
        return int(value)
    if tp is float:
        return float(value)
    if tp is str:
        if isinstance(value, (Mapping, list, tuple)):
            raise TypeError("a group or list is not text")
        return str(value)
    if tp is Path:
        return Path(value)
    if origin is tuple:
        if not isinstance(value, (list, tuple)):
            raise TypeError("not a list")
        if len(args) == 2 and args[1] is Ellipsis:
            return tuple(_convert(args[0], v, where, f"{key}[{i}]") for i, v in enumerate(value))
        if args and len(args) != len(value):
            raise ValueError(f"{len(args)} values expected")
        return tuple(_convert(a, v, where, f"{key}[{i}]") for i, (a, v) in enumerate(zip(args, value))) \
            if args else tuple(value)
    if tp is dict or origin is dict:
        if not isinstance(value, Mapping):
            raise TypeError("not a group")
        return dict(value)
    raise TgtError(f"{where}: {key}: no conversion to {tp!r}")


def _bool(value) -> bool:
    """Hydra gives booleans; a direct caller may give "true"/"false" (or 1/0)."""
    if isinstance(value, bool):
        return value
    if isinstance(value, str) and value.strip().lower() in TRUE + FALSE:
        return value.strip().lower() in TRUE
    if isinstance(value, int) and value in (0, 1):
        return bool(value)
    raise ValueError("not a boolean")


def _describe(tp) -> str:
    names = {bool: "true or false", int: "a whole number", float: "a number", str: "text", Path: "a path",
             type(None): "null", dict: "a group"}
    if tp in names:
        return names[tp]
    origin, args = typing.get_origin(tp), typing.get_args(tp)
    if origin is tuple:
        return "a list" if not args or args[-1] is Ellipsis else f"a list of {len(args)} values"
    if origin is dict:
        return "a group"
    return getattr(tp, "__name__", str(tp))
