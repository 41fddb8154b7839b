"""The two text models: a BERT encoder with a per-token linear head, read out per word.

Both keep BertForTokenClassification's exact weight layout (`bert.*` without pooler, `dropout`, `classifier`),
so the folder that tgt_dataset.text.model_folder.save_model_folder writes from them (with
`architectures=["BertForTokenClassification"]`) gives the same token logits with plain
`AutoModelForTokenClassification.from_pretrained(dir)`. A word's logits are the mean of its sub-tokens'
logits; because the head is linear this equals the head applied to the mean of the sub-token vectors, which
is exactly what frozen mode trains on. Settings that users need for the post-processing (label set, pooling,
smoothing window, threshold) are recorded in config.json."""

from __future__ import annotations

import copy
from dataclasses import dataclass

import torch
from torch import nn
from transformers.modeling_outputs import ModelOutput
from transformers.models.bert.modeling_bert import BertModel, BertPreTrainedModel

from tgt_dataset.errors import TgtError
from tgt_dataset.text.encoder import load_bert
from tgt_dataset.text.model_folder import GESTURE_TYPE, WORD_POOLING, WORD_SELECTION
from tgt_dataset.text.word_batches import pool_by_word

from .data import LABELS


@dataclass
class WordTaggerOutput(ModelOutput):
    logits: torch.Tensor | None = None  # (B, T, C) per token, as BertForTokenClassification
    word_logits: torch.Tensor | None = None  # (B, W, C) mean over each word's sub-tokens


class BertWordTagger(BertPreTrainedModel):
    """BERT + dropout + Linear per token; word logits pooled from token logits."""

    def __init__(self, config):
        super().__init__(config)
        self.num_labels = config.num_labels
        self.bert = BertModel(config, add_pooling_layer=False)
        p = getattr(config, "classifier_dropout", None)
        self.dropout = nn.Dropout(config.hidden_dropout_prob if p is None else p)
        self.classifier = nn.Linear(config.hidden_size, config.num_labels)
        self.post_init()

    def forward(self, input_ids=None, attention_mask=None, token_type_ids=None, word_index=None, **_):
        hidden = self.bert(input_ids=input_ids, attention_mask=attention_mask,
                           token_type_ids=token_type_ids).last_hidden_state
        logits = self.classifier(self.dropout(hidden))
        words = None
        if word_index is not None:
            words = pool_by_word(logits, word_index, int(word_index.max().clamp(min=0)) + 1)
        return WordTaggerOutput(logits=logits, word_logits=words)


class BertForGestureType(BertWordTagger):
    """Per-word Beat / Imagistic / No-Gesture logits (config.id2label)."""


class BertForImagisticWordSelection(BertWordTagger):
    """One logit per token/word: sigmoid gives how likely the word represents an imagistic gesture."""


CLASSES = {GESTURE_TYPE: BertForGestureType, WORD_SELECTION: BertForImagisticWordSelection}


def build_model(task: str, encoder: str, *, settings: dict, seed: int = 0) -> BertWordTagger:
    """A fresh model: the encoder's weights (resolved spec, see tgt_dataset.text.encoder.resolve_encoder) and
    a seeded new head. `settings` go into config.json (smoothing_window, augmentation, training_mode, ...)."""
    if task not in CLASSES:
        raise TgtError(f"unknown task {task!r}")
    bert = load_bert(encoder, seed=seed)
    config = copy.deepcopy(bert.config)
    if task == GESTURE_TYPE:
        config.num_labels = len(LABELS)
        config.id2label = {i: name for i, name in enumerate(LABELS)}
        config.label2id = {name: i for i, name in enumerate(LABELS)}
    else:
        config.num_labels = 1
        config.id2label = {0: "imagistic_word"}
        config.label2id = {"imagistic_word": 0}
    config.tgt_task = task
    config.word_pooling = WORD_POOLING
    config.encoder_source = "tiny" if encoder == "tiny" else str(encoder)
    for k, v in settings.items():
        setattr(config, k, v)
    with torch.random.fork_rng(devices=[]):
        torch.manual_seed(seed)
        model = CLASSES[task](config)
        nn.init.normal_(model.classifier.weight, std=config.initializer_range)
        nn.init.zeros_(model.classifier.bias)
    missing = model.bert.load_state_dict(bert.state_dict(), strict=False)
    if missing.missing_keys:
        raise TgtError(f"encoder {encoder}: weights missing for {missing.missing_keys[:3]}")
    return model

