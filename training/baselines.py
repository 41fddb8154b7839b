"""Two baselines for the gesture-type classifier, measured on the same words in the same run.

majority: every word gets the most frequent training label.
bow-logreg: a multinomial logistic regression on a bag of words over the same five-word window (the word
itself as one feature set, the words within +-2 as another), its probabilities smoothed with that window."""

from __future__ import annotations

from collections import Counter

import numpy as np

from tgt_dataset.text.word_probs import smooth_probs

from .data import IGNORE, LABELS, TextExample


def majority_label(train: list[TextExample]) -> int:
    c = Counter(l for e in train for l in e.labels if l != IGNORE)
    return min(c, key=lambda k: (-c[k], k))  # ties: the lower class id


def majority_probs(label: int, texts: list[TextExample]) -> list[np.ndarray]:
    out = []
    for e in texts:
        p = np.zeros((len(e.words), len(LABELS)))
        p[:, label] = 1.0
        out.append(p)
    return out


def window_features(words: tuple[str, ...] | list[str], window: int = 5) -> list[dict[str, float]]:
    """Per word: w=<word> plus c=<neighbour> for the other words of its centred window (lower-cased)."""
    left = (window - 1) // 2
    right = window - 1 - left
    low = [w.lower() for w in words]
    out = []
    for i, w in enumerate(low):
        f = {f"w={w}": 1.0}
        for j in range(max(i - left, 0), min(i + right + 1, len(low))):
            if j != i:
                f[f"c={low[j]}"] = f.get(f"c={low[j]}", 0.0) + 1.0
        out.append(f)
    return out


class BowLogReg:
    """Bag-of-words logistic regression with the classifier's window (features and smoothing)."""

    def __init__(self, window: int = 5, class_weight: str | None = "balanced", seed: int = 0, C: float = 1.0):
        self.window, self.class_weight, self.seed, self.C = window, class_weight, seed, C

    def fit(self, train: list[TextExample]) -> "BowLogReg":
        from sklearn.feature_extraction import DictVectorizer
        from sklearn.linear_model import LogisticRegression

        feats, ys = [], []
        for e in train:
            for f, l in zip(window_features(e.words, self.window), e.labels):
                if l != IGNORE:
                    feats.append(f)
                    ys.append(l)
        self.vec = DictVectorizer()
        X = self.vec.fit_transform(feats)
        self.clf = LogisticRegression(C=self.C, max_iter=2000, class_weight=self.class_weight,
                                      random_state=self.seed)
        self.clf.fit(X, np.asarray(ys))
        return self

    def word_probs(self, texts: list[TextExample], smooth: bool = True) -> list[np.ndarray]:
        out = []
        for e in texts:
            if not e.words:
                out.append(np.zeros((0, len(LABELS))))
                continue
            p = np.zeros((len(e.words), len(LABELS)))
            p[:, self.clf.classes_] = self.clf.predict_proba(self.vec.transform(window_features(e.words, self.window)))
            out.append(smooth_probs(p, self.window) if smooth else p)
        return out
