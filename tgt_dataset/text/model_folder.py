"""The saved text-model folder: the gesture-type classifier and the imagistic word selector, written and read
here so the format has one home (docs/decisions/text-models.md §4).

A folder is a Hugging Face BertForTokenClassification checkpoint with its tokenizer files, plus, for a model
trained in frozen mode, the word head:
  config.json           architectures=["BertForTokenClassification"], id2label, tgt_task (GESTURE_TYPE or
                        WORD_SELECTION), word_pooling, smoothing_window, token_head_smoothing_window, word_head
                        (word_head_spec), the selector's threshold, and what training records
  model.safetensors     the encoder and its linear token head
  word_head.safetensors WORD_HEAD_FILE: the BiGRU WordHead's tensors (frozen mode only)
  tokenizer files
`save_model_folder` writes these files (training adds its records beside them: training_args.json, ...);
`load_classifier` / `load_word_selector` read a folder into a GestureTypeClassifier / WordSelector with
transformers, safetensors and torch alone, so the generator (library_build) uses them without importing
`training`. A word's logits are the word head's (when the folder has one and use_word_head=True) or the mean
of its sub-tokens' token logits.

With transformers alone (no tgt installed):
    model = AutoModelForTokenClassification.from_pretrained(dir); tok = AutoTokenizer.from_pretrained(dir)
    enc = tok(words, is_split_into_words=True, return_tensors="pt")
    token_logits = model(**enc).logits[0]
then `word_probs_from_token_logits(token_logits, enc.word_ids(), window=config.smoothing_window,
bias=config.type_bias)` (tgt_dataset.text.word_probs): mean of each word's sub-token logits -> plus the prior
calibration's per-class bias (training/calibrate.py; absent or null: none) -> softmax -> mean over a centred window
of `smoothing_window` words (narrower at the text's ends) -> argmax is the type. (A frozen model's token head
has its own window and bias, config.token_head_smoothing_window and token_head_type_bias; `smoothing_window`
and `type_bias` are its word head's.) The word
selector: sigmoid of the word's mean logit."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import torch
from torch import nn

from ..errors import TgtError
from ..model_files import model_load_error
from .encoder import hub_offline, load_tokenizer, quiet_transformers, resolve_device
from .word_batches import model_word_logits, pooled_layers, run_word_batches, split_words
from .word_probs import sigmoid, smooth_probs, softmax

GESTURE_TYPE = "gesture_type"  # config.tgt_task of the classifier
WORD_SELECTION = "imagistic_word_selection"  # config.tgt_task of the word selector
WORD_POOLING = "mean_subtoken_logits"  # config.word_pooling: a word's logits from its sub-tokens'
WORD_HEAD_FILE = "word_head.safetensors"


def word_head_spec(layers, dim_in: int, hidden: int, dropout: float) -> dict:
    """config.word_head of a folder with a WordHead: the encoder layers its features pool (see
    word_batches.pooled_layers), their width and the head's shape; load_word_head reads it back."""
    return {"type": "bigru", "layers": list(layers), "dim_in": int(dim_in), "hidden": hidden, "dropout": dropout,
            "file": WORD_HEAD_FILE}


class WordHead(nn.Module):
    """Frozen mode's classifier: a 1-layer bidirectional GRU over per-word features -> per-word logits.
    It sees the whole text, which a per-token linear probe on frozen features cannot."""

    def __init__(self, dim_in: int, n_labels: int, hidden: int = 64, dropout: float = 0.3):
        super().__init__()
        self.drop = nn.Dropout(dropout)
        self.rnn = nn.GRU(dim_in, hidden, batch_first=True, bidirectional=True)
        self.out = nn.Linear(2 * hidden, n_labels)

    def forward(self, x, lengths):
        """x (B, W, dim_in) padded, lengths (B,) -> (B, W, n_labels) (padding rows are meaningless)."""
        packed = nn.utils.rnn.pack_padded_sequence(self.drop(x), lengths.cpu(), batch_first=True,
                                                   enforce_sorted=False)
        h, _ = self.rnn(packed)
        h, _ = nn.utils.rnn.pad_packed_sequence(h, batch_first=True, total_length=x.shape[1])
        return self.out(self.drop(h))

    def logits_per_text(self, feats: list[np.ndarray], batch_size: int = 64) -> list[np.ndarray]:
        device = self.out.weight.device
        out: list = [None] * len(feats)
        order = sorted(range(len(feats)), key=lambda i: len(feats[i]))
        with torch.inference_mode():
            for k in range(0, len(order), batch_size):
                idx = order[k:k + batch_size]
                x, lengths = pad_features([feats[i] for i in idx], device)
                y = self(x, lengths).float().cpu().numpy()
                for row, i in enumerate(idx):
                    out[i] = y[row, : len(feats[i])]
        return out


def pad_features(feats: list[np.ndarray], device: str = "cpu"):
    """Per-text (n_i, D) arrays -> zero-padded (B, max n, D) float32 tensor and lengths (B,); an empty text
    gets one zero row (the GRU needs a length >= 1)."""
    lengths = torch.tensor([max(len(f), 1) for f in feats])
    x = torch.zeros(len(feats), int(lengths.max()), feats[0].shape[-1] if feats else 1)
    for i, f in enumerate(feats):
        if len(f):
            x[i, : len(f)] = torch.from_numpy(np.asarray(f, np.float32))
    return x.to(device), lengths


# -- writing -------------------------------------------------------------------------------------------------
def save_model_folder(model, tokenizer, path, word_head=None) -> None:
    """save_pretrained in BertForTokenClassification layout (model: any module with that state-dict layout and
    a BertConfig, such as training's BertWordTagger), the tokenizer files, and the word head (frozen mode) as
    WORD_HEAD_FILE. config.word_head (word_head_spec) must already describe the head."""
    hub_offline()
    from safetensors.torch import save_file
    from transformers import BertForTokenClassification

    path = Path(path)
    plain = BertForTokenClassification(model.config)
    plain.load_state_dict(model.state_dict())
    with quiet_transformers():
        plain.save_pretrained(path)
        tokenizer.save_pretrained(path)
    if word_head is not None:
        state = {k: v.detach().cpu().contiguous() for k, v in word_head.state_dict().items()}
        save_file(state, str(path / WORD_HEAD_FILE), metadata={"format": "pt"})


# -- reading -------------------------------------------------------------------------------------------------
def load_word_head(path, config, device: str = "cpu") -> WordHead | None:
    """The folder's WordHead (config.word_head describes it), or None when it has none."""
    spec = getattr(config, "word_head", None)
    if not spec:
        return None
    f = Path(path) / spec.get("file", WORD_HEAD_FILE)
    if not f.is_file():
        raise TgtError(f"{path}: config.json names a word head but {f.name} is missing")
    from safetensors.torch import load_file

    try:
        head = WordHead(int(spec["dim_in"]), int(config.num_labels), int(spec.get("hidden", 64)),
                        float(spec.get("dropout", 0.0)))
        head.load_state_dict(load_file(str(f)))
    except Exception as e:  # safetensors' SafetensorError, a spec or tensors of another shape: one line
        raise model_load_error(f, "word head", e) from None
    return head.to(device).eval()


def load_text_model(path, task: str, device: str = "cpu"):
    """(AutoModelForTokenClassification in eval mode, tokenizer, device) of a folder whose config.json says
    tgt_task == task (GESTURE_TYPE or WORD_SELECTION)."""
    hub_offline()
    from transformers import AutoModelForTokenClassification

    path = Path(path)
    if not (path / "config.json").is_file():
        raise TgtError(f"{path}: not a model folder (no config.json)")
    device = resolve_device(device)
    try:
        with quiet_transformers():
            model = AutoModelForTokenClassification.from_pretrained(path, local_files_only=True)
    except Exception as e:  # transformers raises OSError, ValueError, SafetensorError, RecursionError, ...
        raise model_load_error(path, "text model", e) from None
    found = getattr(model.config, "tgt_task", None)
    if found != task:
        raise TgtError(f"{path}: holds a {found or 'non-tgt'} model, not a {task} model")
    try:
        tok = load_tokenizer(str(path.resolve()))
    except Exception as e:
        raise model_load_error(path, "text model's tokenizer", e) from None
    return model.to(device).eval(), tok, device


def _as_words(words) -> list[str]:
    return split_words(words) if isinstance(words, str) else [str(w) for w in words]


class _WordModel:
    """Word logits from a saved folder: its word head when it has one (frozen mode), else the token head
    (fine-tuned models, or use_word_head=False: the path a transformers-only user has)."""

    def __init__(self, model, tokenizer, device: str = "cpu", max_tokens: int = 256, word_head=None):
        self.model, self.tokenizer, self.device, self.max_tokens = model, tokenizer, device, max_tokens
        self.word_head = word_head
        self.head_layers = tuple(getattr(model.config, "word_head", {}).get("layers", (-1,))) if word_head else ()

    def word_logits(self, texts: list, batch_size: int = 32, progress: bool = False) -> list[np.ndarray]:
        texts = [_as_words(t) for t in texts]
        if self.word_head is None:
            return model_word_logits(self.model, self.tokenizer, texts, self.max_tokens, batch_size, self.device,
                                     progress)
        bert = self.model.base_model

        def fn(inputs, word_index, n):
            return pooled_layers(bert, inputs, word_index, n, self.head_layers)

        cfg = self.model.config
        limit = min(int(self.max_tokens), int(cfg.max_position_embeddings))
        feats = run_word_batches(self.tokenizer, texts, limit, fn, cfg.hidden_size * len(self.head_layers),
                                 batch_size, self.device, progress, desc="predicting")
        return self.word_head.logits_per_text(feats)


class GestureTypeClassifier(_WordModel):
    """Per-word (type, {label: prob}) from a saved classifier, smoothed with its window."""

    def __init__(self, model, tokenizer, device: str = "cpu", window: int | None = None, max_tokens: int = 256,
                 word_head=None):
        super().__init__(model, tokenizer, device, max_tokens, word_head)
        cfg = model.config
        self.labels = tuple(cfg.id2label[i] for i in range(cfg.num_labels))
        if window is None:  # the window chosen on validation for the path in use
            window = getattr(cfg, "smoothing_window", 1) if word_head is not None else \
                getattr(cfg, "token_head_smoothing_window", getattr(cfg, "smoothing_window", 1))
        self.window = int(window)
        # the prior calibration fitted on validation (training/calibrate.py) for the head in use; none: zeros
        # (type_bias goes with smoothing_window, token_head_type_bias with a frozen model's token head)
        bias = getattr(cfg, "type_bias", None) if word_head is not None else \
            getattr(cfg, "token_head_type_bias", getattr(cfg, "type_bias", None))
        self.bias = np.asarray(bias if bias else np.zeros(len(self.labels)), float)

    def word_probs(self, texts: list, smooth: bool = True, batch_size: int = 32,
                   progress: bool = False) -> list[np.ndarray]:
        """(n_words, n_labels) probabilities per text (a text: a list of words or a string): softmax of the word
        logits plus the calibration bias, then the window."""
        return [smooth_probs(softmax(l + self.bias), self.window if smooth else 1) if len(l)
                else np.zeros((0, len(self.labels))) for l in self.word_logits(texts, batch_size, progress)]

    def predict_texts(self, texts: list, smooth: bool = True) -> list[list[tuple[str, dict[str, float]]]]:
        return [[(self.labels[int(np.argmax(r))], {l: float(v) for l, v in zip(self.labels, r)}) for r in p]
                for p in self.word_probs(texts, smooth)]

    def predict_words(self, words) -> list[tuple[str, dict[str, float]]]:
        """words: a list of words (or a text, split with split_words) -> [(type, {label: prob}), ...]."""
        return self.predict_texts([words])[0]


class WordSelector(_WordModel):
    """Per-word imagistic scores in [0, 1] from a saved word selector; `threshold` (chosen on validation
    when trained) turns them into selections."""

    def __init__(self, model, tokenizer, device: str = "cpu", max_tokens: int = 256, word_head=None):
        super().__init__(model, tokenizer, device, max_tokens, word_head)
        self.threshold = float(getattr(model.config, "threshold", 0.5))

    def score_texts(self, texts: list, batch_size: int = 32, progress: bool = False) -> list[np.ndarray]:
        return [sigmoid(l[:, 0]) for l in self.word_logits(texts, batch_size, progress)]

    def score_words(self, words) -> np.ndarray:
        return self.score_texts([words])[0]

    def select(self, words) -> list[int]:
        """Indices of the words scored at or above the threshold."""
        return [int(i) for i in np.flatnonzero(self.score_words(words) >= self.threshold)]


def load_classifier(path, device: str = "cpu", window: int | None = None,
                    use_word_head: bool = True) -> GestureTypeClassifier:
    model, tok, device = load_text_model(path, GESTURE_TYPE, device)
    head = load_word_head(path, model.config, device) if use_word_head else None
    return GestureTypeClassifier(model, tok, device, window, word_head=head)


def load_word_selector(path, device: str = "cpu", use_word_head: bool = True) -> WordSelector:
    model, tok, device = load_text_model(path, WORD_SELECTION, device)
    head = load_word_head(path, model.config, device) if use_word_head else None
    return WordSelector(model, tok, device, word_head=head)
