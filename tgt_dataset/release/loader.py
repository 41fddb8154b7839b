"""Load a release into a PyTorch-ready dataset (parquet read with pyarrow; no network)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pyarrow.parquet as pq
import torch
from torch.utils.data import Dataset

from ..errors import TgtError
from ..records import GESTURE_TYPES


class GestureTypeDataset(Dataset):
    """One item per gesture: {"pose": (T, 13, 3) float tensor, "label": int, "words": [...], "remark": [...], ...}."""

    def __init__(self, release_dir, split: str = "train"):
        files = sorted(Path(release_dir).glob(f"data/{split}-*.parquet"))
        if not files:
            raise TgtError(f"{release_dir}: no {split!r} split (data/{split}-*.parquet)")
        self.table = pq.read_table(files).to_pylist() if len(files) == 1 else \
            [r for f in files for r in pq.read_table(f).to_pylist()]
        self.labels = list(GESTURE_TYPES)

    def __len__(self) -> int:
        return len(self.table)

    def __getitem__(self, i: int) -> dict:
        r = self.table[i]
        pose = np.asarray(r["pose_3d"], dtype=np.float32).reshape(-1, 13, 3)
        return {"pose": torch.from_numpy(pose), "label": int(r["gesture_type"]), "gesture_id": r["gesture_id"],
                "words": [w["word"] for w in _words(r["words"])], "remark": list(r["remark"]), "fps": r["fps"]}


def _words(w):
    # datasets stores a Sequence of dicts as a dict of lists
    if isinstance(w, dict):
        return [dict(zip(w, vals)) for vals in zip(*w.values())]
    return w


def collate_padded(items: list[dict]) -> dict:
    """Pad motions to the longest in the batch; `mask` marks real frames."""
    n = max(len(it["pose"]) for it in items)
    pose = torch.zeros(len(items), n, 13, 3)
    mask = torch.zeros(len(items), n, dtype=torch.bool)
    for i, it in enumerate(items):
        pose[i, : len(it["pose"])] = it["pose"]
        mask[i, : len(it["pose"])] = True
    return {"pose": pose, "mask": mask, "label": torch.tensor([it["label"] for it in items]),
            "gesture_id": [it["gesture_id"] for it in items], "remark": [it["remark"] for it in items]}
