"""Keys every command's config shares (configs/common.yaml), read once so handlers that check their own keys
stay in step with the file."""

from __future__ import annotations

from pathlib import Path

import yaml

CONFIG_DIR = Path(__file__).resolve().parent.parent / "configs"
COMMON_KEYS = frozenset(yaml.safe_load((CONFIG_DIR / "common.yaml").read_text()) or {})


def check_options(cfg: dict, keys, command: str, *, require: bool = False) -> None:
    """A handler called directly (not through the CLI, whose hydra config is strict) gets the same check:
    unknown keys are an error naming what is accepted; with `require`, so are missing ones."""
    from .errors import TgtError

    keys = set(keys)
    unknown = set(cfg) - keys - COMMON_KEYS
    if unknown:
        raise TgtError(f"{command}: unknown option(s) {', '.join(sorted(unknown))}; accepted: "
                       f"{', '.join(sorted(keys))}")
    missing = keys - set(cfg)
    if require and missing:
        raise TgtError(f"{command}: missing option(s) {', '.join(sorted(missing))}")
