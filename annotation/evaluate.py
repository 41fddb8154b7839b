"""Scores of an aggregation against known answers (synthetic crowd, gold labels): label accuracy, recovery
of worker reliabilities, span boundary error in milliseconds."""

from __future__ import annotations

import numpy as np
import pandas as pd


def label_accuracy(pred, truth) -> dict:
    """Accuracy over items with a true label; `coverage` = share of those the prediction labels at all
    (pred < 0 or "" = unlabelled counts as wrong in `accuracy`, is left out of `accuracy_labelled`)."""
    pred, truth = np.asarray(pred, dtype=object), np.asarray(truth, dtype=object)
    has_truth = np.array([t not in ("", None) and not (isinstance(t, (int, np.integer)) and t < 0) for t in truth])
    labelled = np.array([p not in ("", None) and not (isinstance(p, (int, np.integer)) and p < 0) for p in pred])
    n = int(has_truth.sum())
    right = (pred == truth) & has_truth & labelled
    return {"n": n, "accuracy": float(right.sum() / n) if n else float("nan"),
            "coverage": float((labelled & has_truth).sum() / n) if n else float("nan"),
            "accuracy_labelled": float(right.sum() / (labelled & has_truth).sum()) if (labelled & has_truth).any()
            else float("nan")}


def reliability_recovery(estimated: np.ndarray, true: np.ndarray, weights=None) -> dict:
    """Compare (W, K, K) confusion matrices: Pearson correlation of the per-worker mean diagonal (the
    worker's accuracy), mean absolute error of that accuracy, and mean absolute error of all cells."""
    est_acc = np.einsum("jkk->jk", estimated).mean(axis=1)
    true_acc = np.einsum("jkk->jk", true).mean(axis=1)
    ok = np.isfinite(est_acc) & np.isfinite(true_acc)
    if weights is not None:
        ok &= np.asarray(weights) > 0
    corr = float(np.corrcoef(est_acc[ok], true_acc[ok])[0, 1]) if ok.sum() > 2 else float("nan")
    return {"workers": int(ok.sum()), "accuracy_correlation": corr,
            "accuracy_mae": float(np.abs(est_acc[ok] - true_acc[ok]).mean()) if ok.any() else float("nan"),
            "cell_mae": float(np.abs(estimated[ok] - true[ok]).mean()) if ok.any() else float("nan")}


def boundary_errors(pred: pd.DataFrame, truth: pd.DataFrame, min_iou: float = 0.3) -> pd.DataFrame:
    """Match each true gesture (columns clip, start, end[, type]) to the predicted gesture of the same clip
    with the highest temporal IoU (>= min_iou) and report |start| and |end| errors in ms."""
    rows = []
    pred_by_clip = {c: g for c, g in pred.groupby("clip")}
    for r in truth.itertuples(index=False):
        cand = pred_by_clip.get(r.clip)
        best, best_iou = None, 0.0
        if cand is not None:
            inter = np.clip(np.minimum(cand["end"], r.end) - np.maximum(cand["start"], r.start), 0, None)
            union = np.maximum(cand["end"], r.end) - np.minimum(cand["start"], r.start)
            iou = (inter / union).to_numpy()
            k = int(np.argmax(iou))
            best, best_iou = cand.iloc[k], float(iou[k])
        matched = best is not None and best_iou >= min_iou
        rows.append({"clip": r.clip, "start": r.start, "end": r.end, "matched": matched, "iou": best_iou,
                     "start_error_ms": abs(best["start"] - r.start) * 1000 if matched else np.nan,
                     "end_error_ms": abs(best["end"] - r.end) * 1000 if matched else np.nan,
                     "type_ok": bool(matched and "type" in truth.columns and best["type"] == r.type)})
    return pd.DataFrame(rows)


def boundary_summary(errors: pd.DataFrame) -> dict:
    e = np.concatenate([errors["start_error_ms"].dropna(), errors["end_error_ms"].dropna()])
    return {"gestures": int(len(errors)), "matched": float(errors["matched"].mean()) if len(errors) else float("nan"),
            "median_ms": float(np.median(e)) if len(e) else float("nan"),
            "mean_ms": float(e.mean()) if len(e) else float("nan"),
            "type_accuracy_matched": float(errors.loc[errors["matched"], "type_ok"].mean())
            if errors["matched"].any() else float("nan")}
