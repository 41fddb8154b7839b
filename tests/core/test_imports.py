"""Imports run one way: tgt_dataset <- annotation <- training, library_build (training and library_build
exchange artifacts, not code). cli.py and demo.py dispatch to every package lazily and are exempt."""

import ast
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
FORBIDDEN = {
    "tgt_dataset": {"annotation", "training", "library_build"},
    "annotation": {"training", "library_build"},
    "training": {"library_build"},
    "library_build": {"training"},
}
EXEMPT = {"tgt_dataset/cli.py", "tgt_dataset/demo.py"}


def imported_packages(path: Path) -> set[str]:
    tree = ast.parse(path.read_text())
    out = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            out |= {a.name.split(".")[0] for a in node.names}
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            out.add(node.module.split(".")[0])
    return out


def test_import_direction():
    bad = []
    for pkg, forbidden in FORBIDDEN.items():
        for f in (ROOT / pkg).rglob("*.py"):
            rel = f.relative_to(ROOT).as_posix()
            if rel in EXEMPT:
                continue
            hit = imported_packages(f) & forbidden
            if hit:
                bad.append(f"{rel} imports {sorted(hit)}")
    assert not bad, "; ".join(bad)
