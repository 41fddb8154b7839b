"""Training loops: frozen encoder with cached word features (CPU), or full fine-tuning (GPU).

Frozen: every training and validation text is encoded once by the frozen encoder; each word's features are
the means over its sub-tokens of the embedding layer's output and of the last layer, cached as float16. Two
heads are trained on the cache: the word head (a BiGRU over the text's words: the model's classifier) and
the linear token head on the last-layer part (what a transformers-only user runs). Fine-tune: the whole
encoder with the linear token head, AdamW and a linear warm-up/decay schedule. Every loop keeps the epoch
with the best validation score (macro-F1 after window smoothing for the classifier, average precision for
the word selector)."""

from __future__ import annotations

import logging
import time
from contextlib import contextmanager
from dataclasses import dataclass, field, replace

import numpy as np
import torch
from torch import nn
from tqdm.auto import tqdm

from tgt_dataset.errors import TgtError
from tgt_dataset.text.encoder import TextEncoder, encode_word_lists
from tgt_dataset.text.model_folder import GESTURE_TYPE, WordHead, pad_features
from tgt_dataset.text.word_batches import build_inputs, chunk_words, model_word_logits, word_token_ids
from tgt_dataset.text.word_probs import sigmoid, smooth_probs, softmax

from .data import IGNORE, LABELS
from .metrics import classification_metrics, selector_metrics
from .model import BertWordTagger

log = logging.getLogger(__name__)

MODE_DEFAULTS = {"frozen": {"epochs": 15, "lr": 1e-3, "batch_size": 32},
                 "finetune": {"epochs": 3, "lr": 3e-5, "batch_size": 16}}
HEAD_LAYERS = (0, -1)  # word head features by default: the embedding layer's output and the last layer
TOKEN_HEAD_BATCH = 1024  # words per step for the linear token head (frozen mode)


@dataclass(frozen=True)
class TrainSettings:
    mode: str = "frozen"  # frozen | finetune
    epochs: int | None = None  # None: the mode's default (MODE_DEFAULTS)
    lr: float | None = None
    batch_size: int | None = None  # texts per step
    weight_decay: float = 0.01
    class_weights: str = "balanced"  # balanced | none
    calibration: str = "paper"  # classifier: paper | validation (the target shares of the logit bias fitted on
    # validation, calibrate.py) | none
    warmup: float = 0.1  # fine-tune: fraction of steps of linear warm-up
    head_hidden: int = 64  # frozen: GRU units per direction of the word head
    head_dropout: float = 0.3  # frozen: dropout on the word head's input and output
    head_layers: tuple[int, ...] = HEAD_LAYERS  # frozen: encoder layers the word head reads (0: embeddings); the
    # last one listed must be the last layer, which also feeds the linear token head
    patience: int = 4  # stop after this many epochs without a better validation score (0: never)
    max_tokens: int = 256
    encode_batch: int = 32
    seed: int = 0
    device: str = "cpu"
    progress: bool = True

    def resolved(self) -> "TrainSettings":
        if self.mode not in MODE_DEFAULTS:
            raise TgtError(f"mode={self.mode!r}; expected frozen or finetune")
        if self.class_weights not in ("balanced", "none"):
            raise TgtError(f"class_weights={self.class_weights!r}; expected balanced or none")
        if self.calibration not in ("paper", "validation", "none"):
            raise TgtError(f"calibration={self.calibration!r}; expected paper, validation or none")
        given = self.head_layers if isinstance(self.head_layers, (list, tuple)) else None
        if not given or not all(isinstance(k, int) and not isinstance(k, bool) for k in given) \
                or len(set(given)) != len(given):
            raise TgtError(f"head_layers={self.head_layers!r}; expected a list of distinct encoder layer numbers "
                           "ending with the last layer, e.g. [0, -1] (0: the embedding layer, -1: the last)")
        layers = tuple(given)
        d = MODE_DEFAULTS[self.mode]
        defaults = {k: (d[k] if getattr(self, k) is None else type(d[k])(getattr(self, k))) for k in d}
        return replace(self, head_layers=layers, **defaults)


@dataclass
class TrainResult:
    history: list[dict] = field(default_factory=list)
    best_epoch: int = 0
    best_val: float | None = None
    best_window: int = 1  # the smoothing window that gave best_val
    seconds: dict = field(default_factory=dict)  # wall time per phase (encode, train); not saved in artifacts


def _class_weights(task: str, y: np.ndarray, how: str) -> torch.Tensor | None:
    if how == "none":
        return None
    if task == GESTURE_TYPE:
        counts = np.bincount(y, minlength=len(LABELS)).astype(float)
        w = np.where(counts > 0, counts.sum() / (len(LABELS) * np.maximum(counts, 1)), 1.0)
        return torch.tensor(w, dtype=torch.float32)
    pos = float(y.sum())
    return torch.tensor([(len(y) - pos) / pos if pos else 1.0], dtype=torch.float32)


def _word_loss(task: str, logits: torch.Tensor, y: torch.Tensor, weights) -> torch.Tensor:
    """Loss on per-word logits (N, C) with targets (N,); IGNORE targets are left out."""
    keep = y != IGNORE
    if not keep.any():
        return logits.sum() * 0.0
    if task == GESTURE_TYPE:
        return nn.functional.cross_entropy(logits[keep], y[keep], weight=weights)
    return nn.functional.binary_cross_entropy_with_logits(logits[keep][:, 0], y[keep].float(), pos_weight=weights)


def validation_score(task: str, word_logits: list[np.ndarray], targets: list[np.ndarray],
                     windows=(1,)) -> tuple[float, int]:
    """(score, window): the classifier's macro-F1 with the best of the candidate smoothing windows (ties: the
    first candidate), the word selector's average precision (window 1)."""
    y = np.concatenate(targets) if targets else np.zeros(0, int)
    keep = y != IGNORE
    if task == GESTURE_TYPE:
        probs = [softmax(l) for l in word_logits]
        best = (-1.0, 1)
        for w in windows:
            pred = np.concatenate([smooth_probs(p, w).argmax(-1) for p in probs])
            f = classification_metrics(y[keep], pred[keep])["macro_f1"]
            best = max(best, (f, w), key=lambda t: t[0])
        return best
    s = np.concatenate([sigmoid(l[:, 0]) for l in word_logits])
    return selector_metrics(y[keep], s[keep])["average_precision"], 1


def _val_loss(task, word_logits, targets, weights) -> float | None:
    if not word_logits:
        return None
    x = torch.tensor(np.concatenate(word_logits), dtype=torch.float32)
    y = torch.tensor(np.concatenate(targets), dtype=torch.long)
    with torch.no_grad():
        return float(_word_loss(task, x, y, weights))


def check_head_layers(layers: tuple[int, ...], n_layers: int) -> None:
    """head_layers against an encoder of n_layers: each in range, no layer twice (-1 and n_layers are one), and
    the last one listed the encoder's last layer, which the linear token head is trained on and, as
    `model(**inputs).logits`, used on."""
    where = (f"head_layers={list(layers)}: this encoder has layers 0 (embeddings) to {n_layers} "
             f"(or -1 to -{n_layers + 1})")
    if any(not -(n_layers + 1) <= k <= n_layers for k in layers):
        raise TgtError(where)
    canonical = [k % (n_layers + 1) for k in layers]
    if len(set(canonical)) != len(canonical):
        raise TgtError(f"{where}; a layer is listed twice")
    if canonical[-1] != n_layers:
        raise TgtError(f"{where}; the last one listed must be the last layer (-1): the token head reads it")


def train_frozen(model: BertWordTagger, tokenizer, task: str, train_words: list[list[str]],
                 train_targets: list[np.ndarray], val_words: list[list[str]], val_targets: list[np.ndarray],
                 settings: TrainSettings, windows=(1,), feature_cache: dict | None = None):
    """Train the word head and model.classifier on cached features (targets per word, IGNORE allowed).

    -> (word head, its TrainResult, the token head's TrainResult). feature_cache (words tuple -> float16
    features) lets several trainings with the same encoder share encodings."""
    s = settings.resolved()
    check_head_layers(s.head_layers, model.config.num_hidden_layers)
    torch.manual_seed(s.seed)
    model.to(s.device)
    t0 = time.perf_counter()
    encoder = TextEncoder("", tokenizer, model.bert.eval(), s.device,
                          min(s.max_tokens, model.config.max_position_embeddings))
    ftrain = _cached_features(encoder, train_words, feature_cache, s, "encoding train")
    fval = _cached_features(encoder, val_words, feature_cache, s, "encoding val")
    t1 = time.perf_counter()
    y_all = np.concatenate(train_targets) if train_targets else np.zeros(0, int)
    if not (y_all != IGNORE).any():
        raise TgtError("no labelled training words")
    weights = _class_weights(task, y_all[y_all != IGNORE], s.class_weights)
    weights = None if weights is None else weights.to(s.device)
    d = model.config.hidden_size
    with _one_thread(s.device):  # small matrix products: extra threads only add contention
        token = _train_token_head(model, task, [f[:, -d:] for f in ftrain], y_all, [f[:, -d:] for f in fval],
                                  val_targets, weights, s, windows)
        t2 = time.perf_counter()
        torch.manual_seed(s.seed)  # the word head does not depend on how long the token head trained
        head = WordHead(len(s.head_layers) * d, model.config.num_labels, s.head_hidden, s.head_dropout).to(s.device)
        word = _train_word_head(head, task, ftrain, train_targets, fval, val_targets, weights, s, windows)
    model.eval()
    word.seconds = {"encode": t1 - t0, "train": time.perf_counter() - t2, "token_head": t2 - t1}
    return head, word, token


def _train_token_head(model, task, ftrain, y_all, fval, val_targets, weights, s, windows) -> TrainResult:
    """The linear token head on pooled last-layer features (equal to pooling its token logits)."""
    keep = y_all != IGNORE
    X = torch.from_numpy(np.concatenate(ftrain)[keep]).to(s.device)
    y = torch.from_numpy(y_all[keep].astype(np.int64)).to(s.device)
    head, drop = model.classifier, model.dropout

    def batch_loss(idx):
        idx = idx.to(s.device)
        return _word_loss(task, head(drop(X[idx].float())), y[idx], weights), len(idx)

    def val_logits():
        with torch.no_grad():
            return [head(torch.from_numpy(f).to(s.device).float()).cpu().numpy() for f in fval]

    return _fit_head(head, (head, drop), f"token head ({task})", len(y), TOKEN_HEAD_BATCH, batch_loss, val_logits,
                     task, val_targets, weights, s, windows)


def _train_word_head(head, task, ftrain, train_targets, fval, val_targets, weights, s, windows) -> TrainResult:
    """The BiGRU word head over each text's cached word features."""

    def batch_loss(idx):
        x, lengths = pad_features([ftrain[i] for i in idx], s.device)
        y = torch.full(x.shape[:2], IGNORE, dtype=torch.long)
        for row, i in enumerate(idx):
            y[row, : len(train_targets[i])] = torch.as_tensor(train_targets[i], dtype=torch.long)
        y = y.to(s.device)
        logits = head(x, lengths)
        loss = _word_loss(task, logits.reshape(-1, logits.shape[-1]), y.reshape(-1), weights)
        return loss, int((y != IGNORE).sum())

    def val_logits():
        return head.logits_per_text([f.astype(np.float32) for f in fval]) if fval else []

    return _fit_head(head, (head,), f"word head ({task})", len(ftrain), s.batch_size, batch_loss, val_logits,
                     task, val_targets, weights, s, windows, clip_norm=5.0)


def _fit_head(head, modules, desc, n_items, batch, batch_loss, val_logits, task, val_targets, weights, s, windows,
              clip_norm: float | None = None) -> TrainResult:
    """AdamW epochs over shuffled batches of item indices (`batch_loss(idx)` -> (mean loss, items counted)),
    validation after each epoch, early stopping, and the best epoch's weights restored into `head`."""
    opt = torch.optim.AdamW(head.parameters(), lr=s.lr, weight_decay=s.weight_decay)
    gen = torch.Generator().manual_seed(s.seed)
    result, best = TrainResult(), None
    bar = tqdm(range(1, s.epochs + 1), desc=desc, unit="epoch", disable=not s.progress)
    for epoch in bar:
        for m in modules:
            m.train()
        total, n = 0.0, 0
        for idx in torch.randperm(n_items, generator=gen).split(batch):
            loss, count = batch_loss(idx)
            opt.zero_grad()
            loss.backward()
            if clip_norm:
                nn.utils.clip_grad_norm_(head.parameters(), clip_norm)
            opt.step()
            total, n = total + loss.item() * count, n + count
        for m in modules:
            m.eval()
        best = _record(result, epoch, total / max(n, 1), task, val_logits(), val_targets, weights, windows, head,
                       best, bar)
        if _patience_out(result, epoch, s):
            break
    if best is not None:
        head.load_state_dict(best)
    head.eval()
    return result


def _patience_out(result: TrainResult, epoch: int, s: TrainSettings) -> bool:
    return bool(s.patience) and result.best_val is not None and epoch - result.best_epoch >= s.patience


@contextmanager
def _one_thread(device: str):
    n = torch.get_num_threads()
    if device == "cpu":
        torch.set_num_threads(1)
    try:
        yield
    finally:
        torch.set_num_threads(n)


def _cached_features(encoder, words, cache, s, desc) -> list[np.ndarray]:
    """Features of each text (a word list), through the cache when given: a text's features depend on its
    words only, so the words are the key."""
    if cache is None:
        return [f.astype(np.float16) for f in
                encode_word_lists(words, encoder, s.encode_batch, s.progress, desc, s.head_layers)]
    keys = [tuple(w) for w in words]
    todo = sorted({k for k in keys if k not in cache})
    if todo:
        feats = encode_word_lists([list(k) for k in todo], encoder, s.encode_batch, s.progress, desc, s.head_layers)
        for k, f in zip(todo, feats):
            cache[k] = f.astype(np.float16)
    return [cache[k] for k in keys]


def _record(result, epoch, train_loss, task, vlog, vtargets, weights, windows, module, best_state, bar):
    """Append an epoch to the history; return the state dict of the best epoch so far."""
    val, window = validation_score(task, vlog, vtargets, windows) if vlog else (None, windows[0])
    vloss = _val_loss(task, vlog, vtargets, weights.cpu() if weights is not None else None) if vlog else None
    result.history.append({"epoch": epoch, "train_loss": train_loss, "val_loss": vloss, "val_metric": val,
                           "val_window": window})
    bar.set_postfix(loss=f"{train_loss:.4f}", val=f"{val:.3f}" if val is not None else "-")
    # without validation texts the last epoch is kept
    if val is None or best_state is None or result.best_val is None or val > result.best_val:
        result.best_epoch, result.best_val, result.best_window = epoch, val, window
        return {k: v.detach().cpu().clone() for k, v in module.state_dict().items()}
    return best_state


# -- fine-tuning ----------------------------------------------------------------------------------------------
def make_pieces(tokenizer, texts: list[list[str]], targets: list, max_tokens: int) -> list[tuple]:
    """Chunk texts to max_tokens: (per-word token ids, per-word targets) per piece."""
    out = []
    for words, tg in zip(texts, targets):
        toks = word_token_ids(tokenizer, list(words))
        for a, b in chunk_words([len(t) for t in toks], max_tokens) if toks else []:
            out.append((toks[a:b], list(tg[a:b])))
    return out


def _token_targets(pieces: list[tuple], max_tokens: int, length: int) -> torch.Tensor:
    """Per-token selector targets aligned with build_inputs: [CLS] 0, word tokens, [SEP] 0, padding IGNORE."""
    room = max_tokens - 2
    out = torch.full((len(pieces), length), IGNORE, dtype=torch.long)
    for b, (toks, tg) in enumerate(pieces):
        row = [0]
        for t, g in zip(toks, tg):
            row += list(g)[: len(t[:room])]
        row = row[: max_tokens - 1] + [0]
        out[b, : len(row)] = torch.tensor(row)
    return out


def _word_targets(pieces: list[tuple], length: int, task: str) -> torch.Tensor:
    out = torch.full((len(pieces), length), IGNORE, dtype=torch.long)
    for b, (_, tg) in enumerate(pieces):
        vals = tg if task == GESTURE_TYPE else [int(any(g)) for g in tg]
        out[b, : len(vals)] = torch.tensor(vals, dtype=torch.long)
    return out


def finetune_step(model, tokenizer, task: str, batch: list[tuple], max_tokens: int, weights, device: str):
    """Loss of one batch of pieces: the classifier's weighted CE on word logits; the word selector's BCE on
    token logits against the authors' per-token targets ([CLS]/[SEP] 0)."""
    inputs = {k: v.to(device) for k, v in build_inputs(tokenizer, [p[0] for p in batch], max_tokens).items()}
    out = model(**inputs)
    if task == GESTURE_TYPE:
        y = _word_targets(batch, out.word_logits.shape[1], task).to(device)
        return _word_loss(task, out.word_logits.reshape(-1, out.word_logits.shape[-1]), y.reshape(-1), weights)
    y = _token_targets(batch, max_tokens, out.logits.shape[1]).to(device)
    return _word_loss(task, out.logits.reshape(-1, 1), y.reshape(-1), weights)


def train_finetune(model: BertWordTagger, tokenizer, task: str, train_words: list[list[str]], train_targets: list,
                   val_words: list[list[str]], val_targets: list[np.ndarray], settings: TrainSettings,
                   windows=(1,), max_steps: int | None = None) -> TrainResult:
    """Fine-tune the whole model. train_targets: per-word class ids (classifier) or per-word lists of
    sub-token targets (word selector); val_targets are per word for both."""
    from transformers import get_linear_schedule_with_warmup

    s = settings.resolved()
    check_head_layers(s.head_layers, model.config.num_hidden_layers)  # the frozen ablation reuses them
    torch.manual_seed(s.seed)
    model.to(s.device)
    limit = min(s.max_tokens, model.config.max_position_embeddings)
    pieces = make_pieces(tokenizer, train_words, train_targets, limit)
    if not pieces:
        raise TgtError("no training texts")
    flat = (np.concatenate([np.asarray(p[1]) for p in pieces]) if task == GESTURE_TYPE
            else np.array([int(any(g)) for p in pieces for g in p[1]]))
    weights = _class_weights(task, flat[flat != IGNORE], s.class_weights)
    weights = None if weights is None else weights.to(s.device)
    steps = s.epochs * ((len(pieces) + s.batch_size - 1) // s.batch_size)
    steps = min(steps, max_steps) if max_steps else steps
    opt = torch.optim.AdamW(model.parameters(), lr=s.lr, weight_decay=s.weight_decay)
    sched = get_linear_schedule_with_warmup(opt, int(s.warmup * steps), max(steps, 1))
    gen = torch.Generator().manual_seed(s.seed)
    result, best_state, done = TrainResult(), None, 0
    t0 = time.perf_counter()
    bar = tqdm(range(1, s.epochs + 1), desc=f"fine-tuning ({task})", unit="epoch", disable=not s.progress)
    for epoch in bar:
        model.train()
        total, n = 0.0, 0
        for idx in torch.randperm(len(pieces), generator=gen).split(s.batch_size):
            if done >= steps:
                break
            loss = finetune_step(model, tokenizer, task, [pieces[i] for i in idx], limit, weights, s.device)
            opt.zero_grad()
            loss.backward()
            nn.utils.clip_grad_norm_(model.parameters(), 1.0)
            opt.step()
            sched.step()
            total, n, done = total + loss.item() * len(idx), n + len(idx), done + 1
        model.eval()
        vlog = model_word_logits(model, tokenizer, val_words, limit, 32, s.device) if val_words else []
        best_state = _record(result, epoch, total / max(n, 1), task, vlog, val_targets, weights, windows,
                             model, best_state, bar)
        if done >= steps or _patience_out(result, epoch, s):
            break
    if best_state is not None:
        model.load_state_dict(best_state)
    model.eval()
    result.seconds = {"train": time.perf_counter() - t0}
    return result

