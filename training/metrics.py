"""Metrics, their text tables and their pictures (confusion matrix, training curves)."""

from __future__ import annotations

import numpy as np

from .data import IGNORE, LABELS


def labelled(labels_list: list, probs_list: list[np.ndarray]) -> tuple[np.ndarray, np.ndarray]:
    """Flatten per-text labels and per-text (n_words, C) probabilities over labelled words only."""
    y = np.concatenate([np.asarray(l, int) for l in labels_list]) if labels_list else np.zeros(0, int)
    p = np.concatenate(probs_list) if probs_list else np.zeros((0, len(LABELS)))
    keep = y != IGNORE
    return y[keep], p[keep]


def classification_metrics(y_true, y_pred, labels=LABELS) -> dict:
    """Per-class precision / recall / F1 / support, macro-F1, accuracy, confusion (rows true, columns predicted)."""
    from sklearn.metrics import confusion_matrix, precision_recall_fscore_support

    ids = list(range(len(labels)))
    y_true, y_pred = np.asarray(y_true, int), np.asarray(y_pred, int)
    p, r, f, s = precision_recall_fscore_support(y_true, y_pred, labels=ids, zero_division=0)
    return {
        "per_class": {name: {"precision": float(p[i]), "recall": float(r[i]), "f1": float(f[i]),
                             "support": int(s[i])} for i, name in enumerate(labels)},
        "macro_f1": float(np.mean(f)) if len(y_true) else 0.0,
        "accuracy": float(np.mean(y_true == y_pred)) if len(y_true) else 0.0,
        "confusion": confusion_matrix(y_true, y_pred, labels=ids).tolist(),
        "labels": list(labels),
        "n_words": int(len(y_true)),
    }


def type_shares(m: dict) -> tuple[dict[str, float], dict[str, float]]:
    """(truth's, predicted) share of each type among the labelled words, from classification_metrics' confusion."""
    c = np.asarray(m["confusion"], float)
    n = max(c.sum(), 1.0)
    return ({l: float(v) for l, v in zip(m["labels"], c.sum(1) / n)},
            {l: float(v) for l, v in zip(m["labels"], c.sum(0) / n)})


def shares_line(m: dict, others: dict[str, dict] | None = None) -> str:
    """`type shares (words): truth Beat .. ...; ours ...; <other> ...` for `tgt eval classifier`."""
    truth, ours = type_shares(m)

    def fmt(d):
        return " ".join(f"{k} {v:.3f}" for k, v in d.items())

    parts = [f"truth {fmt(truth)}", f"ours {fmt(ours)}"]
    parts += [f"{name} {fmt(type_shares(o)[1])}" for name, o in (others or {}).items()]
    return "type shares of the labelled words: " + "; ".join(parts)


def selector_metrics(y_true, scores, threshold: float = 0.5) -> dict:
    """Per-word F1 / precision / recall at the threshold, and average precision (threshold-free)."""
    from sklearn.metrics import average_precision_score, precision_recall_fscore_support

    y, s = np.asarray(y_true, int), np.asarray(scores, float)
    pred = (s >= threshold).astype(int)
    p, r, f, _ = precision_recall_fscore_support(y, pred, average="binary", zero_division=0)
    ap = float(average_precision_score(y, s)) if y.any() else 0.0
    return {"f1": float(f), "precision": float(p), "recall": float(r), "average_precision": ap,
            "threshold": float(threshold), "prevalence": float(y.mean()) if len(y) else 0.0, "n_words": int(len(y))}


def best_threshold(y_true, scores) -> float:
    """The score threshold with the best F1 (ties: the higher threshold); 0.5 when there are no positives."""
    from sklearn.metrics import precision_recall_curve

    y = np.asarray(y_true, int)
    if not y.any() or y.all():
        return 0.5
    p, r, t = precision_recall_curve(y, np.asarray(scores, float))
    f = 2 * p[:-1] * r[:-1] / np.maximum(p[:-1] + r[:-1], 1e-12)
    best = np.flatnonzero(f >= f.max() - 1e-12)[-1]
    return float(t[best])


def report_table(m: dict) -> str:
    lines = [f"{'class':<12}{'precision':>10}{'recall':>10}{'F1':>10}{'support':>10}"]
    for name, v in m["per_class"].items():
        lines.append(f"{name:<12}{v['precision']:>10.3f}{v['recall']:>10.3f}{v['f1']:>10.3f}{v['support']:>10d}")
    lines.append(f"{'macro-F1':<12}{m['macro_f1']:>30.3f}")
    lines.append(f"{'accuracy':<12}{m['accuracy']:>30.3f}")
    return "\n".join(lines)


def confusion_table(m: dict) -> str:
    labels = m["labels"]
    w = max(len(l) for l in labels) + 2
    lines = ["true \\ predicted".ljust(w + 4) + "".join(l.rjust(w) for l in labels)]
    for name, row in zip(labels, m["confusion"]):
        lines.append(name.ljust(w + 4) + "".join(str(v).rjust(w) for v in row))
    return "\n".join(lines)


def plot_confusion(m: dict, path, title: str = "confusion matrix") -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    c = np.asarray(m["confusion"], float)
    norm = c / np.maximum(c.sum(axis=1, keepdims=True), 1)
    fig, ax = plt.subplots(figsize=(4.6, 4))
    ax.imshow(norm, cmap="Blues", vmin=0, vmax=1)
    for i in range(c.shape[0]):
        for j in range(c.shape[1]):
            ax.text(j, i, f"{int(c[i, j])}\n{norm[i, j]:.0%}", ha="center", va="center",
                    color="white" if norm[i, j] > 0.5 else "black", fontsize=8)
    ax.set_xticks(range(len(m["labels"])), m["labels"])
    ax.set_yticks(range(len(m["labels"])), m["labels"])
    ax.set_xlabel("predicted")
    ax.set_ylabel("true")
    ax.set_title(f"{title} (macro-F1 {m['macro_f1']:.3f})", fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def plot_curves(history: list[dict], path, metric: str) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    ep = [h["epoch"] for h in history]
    fig, (a, b) = plt.subplots(1, 2, figsize=(8, 3))
    a.plot(ep, [h["train_loss"] for h in history], label="train")
    if any(h.get("val_loss") is not None for h in history):
        a.plot(ep, [h.get("val_loss") for h in history], label="val")
    a.set_xlabel("epoch")
    a.set_ylabel("loss")
    a.legend()
    b.plot(ep, [h.get("val_metric") for h in history], color="C2")
    b.set_xlabel("epoch")
    b.set_ylabel(f"val {metric}")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
