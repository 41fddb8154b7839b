"""One encoder pass per utterance for every text model the generator uses.

The gesture-type classifier and the word selector trained in frozen mode (docs/training.md) are word heads on
pooled hidden states of the *unchanged* packaged encoder, and the imagistic library embeds words with the last
layer of that same encoder. When the three encoders hold the same weights (checked tensor by tensor at load),
one forward pass with all hidden states gives the classifier's features, the selector's features and the
imagistic query embeddings: the outputs are those of the three separate calls (same tokenisation, same
pooling, same heads), for a third of the encoder time. Any mismatch (a fine-tuned model, another encoder)
leaves the models to run on their own."""

from __future__ import annotations

import logging

import numpy as np

log = logging.getLogger(__name__)


def _same_weights(a, b) -> bool:
    sa, sb = a.state_dict(), b.state_dict()
    common = [k for k in sa if k in sb]
    if not common or any(k.startswith("encoder.") for k in set(sa) ^ set(sb)):
        return False
    import torch

    return all(sa[k].shape == sb[k].shape and torch.equal(sa[k], sb[k]) for k in common)


class SharedTextPass:
    """analyse(words) -> (raw type probabilities (n, C), selector scores (n,) or None, embeddings (n, d))."""

    def __init__(self, classifier, selector, encoder):
        self.clf, self.sel, self.enc = classifier, selector, encoder
        self.bert = encoder.model
        self.tokenizer = encoder.tokenizer
        self.limit = encoder.max_tokens
        layers = list(classifier.head_layers) + (list(selector.head_layers) if selector is not None else []) + [-1]
        n_hidden = int(self.bert.config.num_hidden_layers) + 1
        self.layers = sorted({l % n_hidden for l in layers})
        self.dim = int(self.bert.config.hidden_size)

    @classmethod
    def maybe(cls, classifier, selector, encoder) -> "SharedTextPass | None":
        """A shared pass when every model is a word head on this very encoder, else None (with the reason)."""
        models = [m for m in (classifier, selector) if m is not None]
        if classifier is None or encoder is None:
            return None
        for m in models:
            if getattr(m, "word_head", None) is None:
                log.info("encoder not shared: %s has no frozen-mode word head", type(m).__name__)
                return None
            limit = min(int(m.max_tokens), int(m.model.config.max_position_embeddings))
            if limit != encoder.max_tokens or m.tokenizer.get_vocab() != encoder.tokenizer.get_vocab():
                log.info("encoder not shared: %s tokenises differently", type(m).__name__)
                return None
            if not _same_weights(m.model.base_model, encoder.model):
                log.info("encoder not shared: %s's encoder weights differ from the library's", type(m).__name__)
                return None
        return cls(classifier, selector, encoder)

    def _features(self, words: list[str]) -> np.ndarray:
        import torch

        from tgt_dataset.text.word_batches import pool_by_word, run_word_batches

        layers = self.layers

        def fn(inputs, word_index, n):
            hidden = self.bert(**inputs, output_hidden_states=True).hidden_states
            return torch.cat([pool_by_word(hidden[i], word_index, n) for i in layers], dim=-1)

        return run_word_batches(self.tokenizer, [words], self.limit, fn, self.dim * len(layers), 1,
                                self.enc.device)[0]

    def _slice(self, feats: np.ndarray, layers) -> np.ndarray:
        n_hidden = int(self.bert.config.num_hidden_layers) + 1
        cols = [self.layers.index(l % n_hidden) for l in layers]
        return np.concatenate([feats[:, c * self.dim:(c + 1) * self.dim] for c in cols], axis=1)

    def analyse(self, words: list[str]):
        from tgt_dataset.text.word_probs import sigmoid, softmax

        feats = self._features(list(words))
        logits = self.clf.word_head.logits_per_text([self._slice(feats, self.clf.head_layers)])[0]
        probs = softmax(logits + self.clf.bias) if len(logits) else np.zeros((0, len(self.clf.labels)))
        scores = None
        if self.sel is not None:
            scores = sigmoid(self.sel.word_head.logits_per_text([self._slice(feats, self.sel.head_layers)])[0][:, 0])
        return probs, scores, self._slice(feats, (-1,))
