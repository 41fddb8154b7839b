"""CLI handlers for `tgt release` and `tgt release verify`."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from ..errors import TgtError
from ..params import Common, build_params
from .build import CHECKSUMS, build_release, read_checksums, verify_release

ARTIFACT_KEYS = ("libraries", "classifier", "word_selector", "lifter", "fgd_ae")
CITATION = """@inproceedings{teshima2022gesture,
  title   = {Deep Gesture Generation for Social Robots Using Type-Specific Libraries},
  author  = {Teshima, Hitoshi and Wake, Naoki and Thomas, Diego and Nakashima, Yuta and Kawasaki, Hiroshi and Ikeuchi, Katsushi},
  year    = {2022},
  booktitle = {IEEE/RSJ International Conference on Intelligent Robots and Systems (IROS)}
}
"""


@dataclass(frozen=True, kw_only=True)
class ReleaseOptions(Common):
    """configs/release.yaml (an artifact left empty or absent is not shipped)."""

    version: str
    corpus: str
    out: str
    libraries: str | None
    classifier: str | None
    word_selector: str | None
    lifter: str | None = "auto"
    fgd_ae: str | None
    name: str = "TED Gesture-Type"
    license: str = "cc-by-nc-4.0"
    notes: str | None = ""
    citation: str = CITATION


@dataclass(frozen=True, kw_only=True)
class VerifyOptions(Common):
    """configs/release_verify.yaml."""

    path: str


def release_command(cfg: dict) -> None:
    o = build_params(ReleaseOptions, cfg, "release")
    corpus = Path(o.corpus)
    if not corpus.exists():
        raise TgtError(f"{corpus}: no annotated corpus to release (run `tgt demo` or `tgt annotate aggregate`, "
                       "or pass corpus=<dir>)")
    artifacts = {k: Path(getattr(o, k)) if getattr(o, k) else None for k in ARTIFACT_KEYS}
    if o.lifter == "auto":
        artifacts["lifter"] = _auto_lifter(corpus, o.work)
    target = build_release(o.version, corpus, o.out, artifacts, name=o.name, license=o.license,
                           citation=o.citation, notes=o.notes or "",
                           config={k: v for k, v in cfg.items() if k not in ("citation",)})
    import json

    rec = json.loads((target / "release.json").read_text())
    counts = ", ".join(f"{k} {v}" for k, v in sorted(rec["counts"].items()))
    print(f"released {rec['version']}: {sum(rec['counts'].values())} gestures ({counts}) -> {target}")


def _auto_lifter(corpus: Path, work) -> Path | None:
    """lifter=auto: the lifter whose 3D the corpus carries (the packaged one too), found by its provenance and
    checked by its sha256; else the workspace's lifter when there is one; else none, with the reason logged."""
    import logging

    from ..corpus import read_corpus
    from ..workspace import work_path
    from .provenance_card import lifter_that_lifted

    log = logging.getLogger(__name__)
    found, why = lifter_that_lifted(read_corpus(corpus))
    if found is not None:
        log.info("lifter=auto: shipping %s (%s)", found, why)
        return found
    own = work_path(work, "lifter") if work else None
    if own is not None and Path(own).is_dir():
        log.warning("lifter=auto: %s; shipping the workspace's lifter %s instead", why, own)
        return Path(own)
    log.info("lifter=auto: %s; no lifter shipped", why)
    return None


def verify_command(cfg: dict) -> None:
    path = build_params(VerifyOptions, cfg, "release verify").path
    problems = verify_release(path)
    for p in problems:
        print(p)
    if problems:
        raise TgtError(f"{path}: {len(problems)} problem(s): the release does not match its checksums")
    n = len(read_checksums(Path(path) / CHECKSUMS)[0])
    print(f"ok: {n} files match {CHECKSUMS} in {path}")
