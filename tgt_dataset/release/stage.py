"""CLI handlers for `tgt release` and `tgt release verify`."""

from __future__ import annotations

from pathlib import Path

from ..errors import TgtError
from .build import build_release, verify_release

ARTIFACT_KEYS = ("libraries", "classifier", "word_selector", "lifter", "fgd_ae")


def release_command(cfg: dict) -> None:
    corpus = Path(cfg["corpus"])
    if not corpus.exists():
        raise TgtError(f"{corpus}: no annotated corpus to release (run `tgt demo` or `tgt annotate aggregate`, "
                       "or pass corpus=<dir>)")
    artifacts = {k: Path(cfg[k]) if cfg.get(k) else None for k in ARTIFACT_KEYS}
    target = build_release(str(cfg["version"]), corpus, cfg["out"], artifacts, name=cfg["name"],
                           license=cfg["license"], citation=cfg["citation"], notes=cfg.get("notes") or "",
                           config={k: v for k, v in cfg.items() if k not in ("citation",)})
    import json

    rec = json.loads((target / "release.json").read_text())
    counts = ", ".join(f"{k} {v}" for k, v in sorted(rec["counts"].items()))
    print(f"released {rec['version']}: {sum(rec['counts'].values())} gestures ({counts}) -> {target}")


def verify_command(cfg: dict) -> None:
    problems = verify_release(cfg["path"])
    for p in problems:
        print(p)
    if problems:
        raise TgtError(f"{cfg['path']}: {len(problems)} problem(s): the release does not match its checksums")
    n = sum(1 for line in (Path(cfg["path"]) / "checksums.sha256").read_text().splitlines() if line.strip())
    print(f"ok: {n} files match checksums.sha256 in {cfg['path']}")
