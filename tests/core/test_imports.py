"""Imports run one way: tgt_dataset <- annotation <- training, library_build <- evaluation (training and
library_build exchange artifacts, not code; evaluation drives the generator and may import every package, and
nothing imports it). cli.py and demo.py dispatch to every package lazily and are exempt."""

import ast
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
FORBIDDEN = {
    "tgt_dataset": {"annotation", "training", "library_build", "evaluation"},
    "annotation": {"training", "library_build", "evaluation"},
    "training": {"library_build", "evaluation"},
    "library_build": {"training", "evaluation"},
    "evaluation": set(),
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


def wrong_arrows(root: Path) -> list[str]:
    bad = []
    for pkg, forbidden in FORBIDDEN.items():
        for f in (root / pkg).rglob("*.py"):
            rel = f.relative_to(root).as_posix()
            if rel in EXEMPT:
                continue
            hit = imported_packages(f) & forbidden
            if hit:
                bad.append(f"{rel} imports {sorted(hit)}")
    return bad


def test_import_direction():
    bad = wrong_arrows(ROOT)
    assert not bad, "; ".join(bad)


def test_wrong_arrow_is_caught(tmp_path):
    # every package but evaluation importing evaluation is flagged; evaluation importing the others is not
    files = {"evaluation/stage.py": "from library_build.heldout import check_held_out\nimport training\n",
             "library_build/study.py": "from evaluation.metrics import fgd\n",
             "training/x.py": "def f():\n    import evaluation.stage\n",
             "tgt_dataset/skeletons.py": "from evaluation import metrics\n",
             "tgt_dataset/cli.py": "import evaluation\n"}
    for rel, text in files.items():
        (tmp_path / rel).parent.mkdir(parents=True, exist_ok=True)
        (tmp_path / rel).write_text(text)
    assert sorted(wrong_arrows(tmp_path)) == ["library_build/study.py imports ['evaluation']",
                                              "tgt_dataset/skeletons.py imports ['evaluation']",
                                              "training/x.py imports ['evaluation']"]
