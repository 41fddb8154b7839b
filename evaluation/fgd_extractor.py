"""Which FGD feature extractor a command uses: the packaged one (evaluation/models/fgd, trained by
scripts/train_default_fgd.py from the embedded synthetic motion with a fixed seed: the same weights in every
install, so FGD values compare across workspaces) unless `fgd_ae=<folder>` names a workspace's own
(`tgt train fgd-ae`); `fgd_ae=null` computes no FGD.

The extractor's sha256 is the digest of its two defining files (model.pt, fgd_ae.json): the same weights give
the same hash wherever they lie."""

from __future__ import annotations

import hashlib
import json
from pathlib import Path

from tgt_dataset.errors import InputError

PACKAGED = "packaged"
PACKAGED_DIR = Path(__file__).resolve().parent / "models" / "fgd"
DEFINING_FILES = ("model.pt", "fgd_ae.json")
CARD_FILE = "training.json"  # the packaged extractor's data, seed, command and figures (CARD.md in words)


def resolve(value) -> tuple[Path | None, str | None]:
    """`fgd_ae` -> (folder, kind): kind "packaged", "workspace" (a folder the user gave) or None (no FGD)."""
    if value is None or str(value).strip().lower() in ("", "none", "null", "false"):
        return None, None
    if str(value).strip() == PACKAGED:
        if not (PACKAGED_DIR / "fgd_ae.json").is_file():
            raise InputError(PACKAGED_DIR, "the packaged FGD extractor is missing from this install (reinstall tgt, "
                             "or pass fgd_ae=<a `tgt train fgd-ae` folder>)")
        return PACKAGED_DIR, PACKAGED
    p = Path(str(value))
    if not p.exists():
        raise InputError(p, "fgd_ae: no such FGD autoencoder (train one with `tgt train fgd-ae out=<folder>`, or "
                         "leave fgd_ae unset for the packaged extractor)")
    return p, "workspace"


SEEDS_DIR = Path(__file__).resolve().parent / "models" / "fgd_seeds"  # the packaged extractor trained with other
# seeds (same data, `scripts/train_default_fgd.py --train-seed K`): `tgt eval motion`'s ranking check


def resolve_seeds(value) -> list[Path]:
    """`fgd_seeds` -> the extra extractors of the ranking check: packaged (evaluation/models/fgd_seeds/*), none,
    or a folder whose subfolders are `tgt train fgd-ae` outputs."""
    if value is None or str(value).strip().lower() in ("", "none", "null", "false"):
        return []
    root = SEEDS_DIR if str(value).strip() == PACKAGED else Path(str(value))
    if not root.is_dir():
        if str(value).strip() == PACKAGED:
            return []  # an install without them: no ranking check (said in the report)
        raise InputError(root, "fgd_seeds: expected a folder of FGD extractor folders (each with model.pt and "
                               "fgd_ae.json), `packaged` or null")
    return sorted(d for d in root.iterdir() if d.is_dir() and all((d / n).is_file() for n in DEFINING_FILES))


def extractor_sha256(folder) -> str:
    """sha256 over the extractor's defining files' names and sha256s."""
    folder = Path(folder)
    digests = {}
    for name in DEFINING_FILES:
        f = folder / name
        if not f.is_file():
            raise InputError(folder, f"not an FGD autoencoder: no {name}")
        digests[name] = hashlib.sha256(f.read_bytes()).hexdigest()
    return hashlib.sha256(json.dumps(digests, sort_keys=True).encode()).hexdigest()


def provenance(folder: Path, kind: str, model) -> dict:
    """What metrics.json records of the extractor used."""
    from tgt_dataset.artifacts import read_stage

    from .stage import coordinate_name

    out = {"extractor": kind, "sha256": extractor_sha256(folder), "config": _asdict(model.cfg),
           "constant_coordinates_left_out": [coordinate_name(i) for i in model.constant_features()]}
    if kind == PACKAGED:
        card = json.loads((folder / CARD_FILE).read_text()) if (folder / CARD_FILE).is_file() else {}
        out.update(path="evaluation/models/fgd (packaged with tgt)", git_commit=card.get("git_commit", ""),
                   trained_on=card.get("data", {}), command=card.get("command", ""))
    else:
        st = read_stage(folder)
        out.update(path=str(folder), git_commit=st.get("git_commit", ""),
                   trained_on=st.get("inputs", {}).get("corpus", {}))
    return out


def _asdict(cfg) -> dict:
    from dataclasses import asdict

    return asdict(cfg)
