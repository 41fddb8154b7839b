"""Keys every command's config shares (configs/common.yaml), read once so handlers that check their own keys
stay in step with the file."""

from __future__ import annotations

from pathlib import Path

import yaml

CONFIG_DIR = Path(__file__).resolve().parent.parent / "configs"
COMMON_KEYS = frozenset(yaml.safe_load((CONFIG_DIR / "common.yaml").read_text()) or {})
