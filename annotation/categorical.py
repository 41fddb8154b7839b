"""Labels for a plain categorical MTurk batch (one answer per assignment, e.g. an image category): the
answers of one column, aggregated per item with the methods of aggregate.py."""

from __future__ import annotations

import logging
from pathlib import Path

import numpy as np
import pandas as pd

from tgt_dataset.errors import TgtError

from .aggregate import aggregate, encode
from .mturk import assignments, categorical_answers, read_batch, resolve_column
from .workers import FilterParams, filter_assignments

log = logging.getLogger(__name__)


def categorical_labels(results: Path, item: str, answer: str, method: str, options: dict, seed: int,
                       drop_rejected: bool = True, filters: FilterParams | None = None) -> pd.DataFrame:
    """One row per item (item, label, confidence) from a plain categorical MTurk batch."""
    batch = read_batch(results)
    a = assignments(batch)
    item_col = resolve_column(batch, item, "Input.")
    if item_col is None:
        raise TgtError(f"{results}: no item column {item!r}; Input columns: {', '.join(batch.input_columns[:10])}")
    labels, bad = categorical_answers(batch, answer)
    use = (labels != "").to_numpy().copy()
    if drop_rejected:
        use &= (a["status"] != "Rejected").to_numpy()
    if filters is not None:
        verdict, _ = filter_assignments(a.assign(duration=np.nan, attention_score=np.nan, answer_problem="", clip=""), filters)
        use &= ~verdict["filtered"].to_numpy()
    item_codes, item_names = encode(batch.table[item_col].astype(str).str.strip())
    worker_codes, worker_names = encode(a["worker"])
    label_codes, label_names = encode(labels[use])
    if len(label_names) < 2:
        label_names = label_names + [f"_unused{k}" for k in range(2 - len(label_names))]
    agg = aggregate(method, item_codes[use], worker_codes[use], label_codes, len(item_names), len(worker_names),
                    len(label_names), seed=seed, **options)
    log.info("%s: %d assignments, %d labels used (%d blank, %d ambiguous), %d workers, EM %d iterations",
             results, len(a), int(use.sum()), bad["blank"], bad["ambiguous"], len(worker_names), agg.n_iter)
    names = np.array(label_names + [""], dtype=object)
    return pd.DataFrame({"item": item_names, "label": names[agg.labels],
                         "confidence": np.round(agg.confidence, 6)})
