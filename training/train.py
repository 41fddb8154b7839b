"""Training the two text models from an annotated corpus, and saving them as model-folder artifacts.

`fit_*` functions take examples and return a trained model (no file IO; the evaluation's ablations reuse
them); `train_*` functions read the corpus, fit, measure on the test split and write the artifact:
  config.json, model.safetensors, tokenizer files    (Hugging Face model folder, BertForTokenClassification)
  word_head.safetensors  frozen mode's BiGRU word head (config.word_head describes it)
  training_args.json   everything needed to train it again (eval's ablations do)
  metrics.json         split sizes, best epoch, validation and test metrics, training history
  confusion.png / curves.png, _stage.json"""

from __future__ import annotations

import logging
from collections import Counter
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np

from tgt_dataset.artifacts import artifact_writer, check_can_write
from tgt_dataset.corpus import corpus_path, read_corpus
from tgt_dataset.errors import TgtError
from tgt_dataset.segment_record import SEGMENTS_FILE, segment_record
from tgt_dataset.text.encoder import load_tokenizer, resolve_encoder
from tgt_dataset.text.model_folder import GESTURE_TYPE, GestureTypeClassifier, save_model_folder, word_head_spec
from tgt_dataset.text.word_probs import smooth_probs, softmax

from .augment import Augmentation, augment
from .calibrate import PAPER_SHARES, fit_prior_bias, label_shares, predicted_shares
from .data import IGNORE, LABELS, TextExample, assign_splits, examples_from_corpus, split_counts
from .loop import TrainResult, TrainSettings, train_finetune, train_frozen
from .metrics import classification_metrics, labelled, plot_confusion, plot_curves
from .model import BertWordTagger, build_model

log = logging.getLogger(__name__)


@dataclass(frozen=True)
class DataSettings:
    """How texts and labels come out of the corpus."""

    sources: tuple[str, ...] = ()  # keep gestures whose source starts with one of these (empty: all)
    uncovered: str = "ignore"  # words in no gesture span: ignore | no_gesture
    split_by: str = "auto"  # classifier: auto | field | video | speaker | text; selector: paper | <those>
    fractions: tuple[float, float, float] = (0.8, 0.1, 0.1)
    sizes: tuple[int, int, int] = (1000, 112, 279)  # the selector's paper split (train, val, test texts)
    seed: int = 0


def load_examples(corpus, data: DataSettings) -> list[TextExample]:
    c = read_corpus(corpus_path(corpus)) if isinstance(corpus, (str, Path)) else corpus
    return examples_from_corpus(c, list(data.sources) or None, data.uncovered)


def classifier_splits(examples: list[TextExample], data: DataSettings) -> list[TextExample]:
    return assign_splits(examples, data.split_by, data.fractions, data.seed)


def parts(examples):
    return ([e for e in examples if e.split == s] for s in ("train", "val", "test"))


@dataclass
class Fitted:
    """A trained model before it is saved: the encoder with its token head, and in frozen mode the word head
    (the predictor) with its own training record."""

    model: BertWordTagger
    tokenizer: object
    result: TrainResult  # of the predictor: the word head (frozen) or the whole model (finetune)
    word_head: object = None
    token_result: TrainResult | None = None  # frozen: the linear token head (the transformers-only path)

    def save(self, path) -> None:
        save_model_folder(self.model, self.tokenizer, path, self.word_head)


WINDOW_CANDIDATES = (5, 3, 1)  # window=auto: the best on validation; ties go to the paper's five words


def window_candidates(window) -> tuple[int, ...]:
    if str(window) == "auto":
        return WINDOW_CANDIDATES
    if int(window) < 1:
        raise TgtError(f"window={window}: expected auto, 1 (off) or more words")
    return (int(window),)


def fit(task: str, model, tok, train_words, frozen_targets, finetune_targets, val_words, val_targets,
        settings: TrainSettings, windows=(1,), feature_cache=None) -> Fitted:
    """Run the mode's loop. The config records the smoothing window chosen with the best epoch and, in frozen
    mode, the word head (config.word_head) and the token head's own window."""
    s = settings.resolved()
    if s.mode == "finetune":
        r = train_finetune(model, tok, task, train_words, finetune_targets, val_words, val_targets, s, windows)
        model.config.smoothing_window = r.best_window
        return Fitted(model, tok, r)
    head, word, token = train_frozen(model, tok, task, train_words, frozen_targets, val_words, val_targets, s,
                                     windows, feature_cache)
    model.config.word_head = word_head_spec(s.head_layers, len(s.head_layers) * model.config.hidden_size,
                                            s.head_hidden, s.head_dropout)
    model.config.smoothing_window = word.best_window
    model.config.token_head_smoothing_window = token.best_window
    return Fitted(model, tok, word, head, token)


# -- gesture-type classifier ----------------------------------------------------------------------------------
def fit_classifier(examples: list[TextExample], encoder, settings: TrainSettings, augmentation: Augmentation,
                   window="auto", feature_cache: dict | None = None) -> tuple[Fitted, int]:
    """-> (Fitted, number of augmented training texts). examples carry their splits."""
    train, val, _ = parts(examples)
    if not train:
        raise TgtError("no training texts (every segment is in val or test); check split settings")
    enc = resolve_encoder(encoder)
    s = settings.resolved()
    aug = augment(train, augmentation, seed=s.seed)
    model = build_model(GESTURE_TYPE, enc, seed=s.seed, settings={
        "augmentation": augmentation.as_dict(), "training_mode": s.mode,
        "label_spec": {"labels": list(LABELS), "ignore_index": IGNORE}})
    targets = [np.array(e.labels) for e in aug]
    fitted = fit(GESTURE_TYPE, model, load_tokenizer(enc), [list(e.words) for e in aug], targets, targets,
                 [list(e.words) for e in val], [np.array(e.labels) for e in val], s, window_candidates(window),
                 feature_cache)
    calibrate_classifier(fitted, val, s)
    return fitted, len(aug)


def calibrate_classifier(fitted: Fitted, val: list[TextExample], s: TrainSettings) -> None:
    """calibration=paper | validation: the per-class logit bias (calibrate.py) of each head, fitted on the
    validation texts with the head's own window to the target shares, stored in the config (type_bias,
    token_head_type_bias) and applied by every reader; the validation shares and macro-F1 before and after are
    kept in config.calibration for metrics.json."""
    cfg = fitted.model.config
    cfg.type_bias = None  # read as no bias; a refit must not keep an old one
    if fitted.word_head is not None:
        cfg.token_head_type_bias = None
    if s.calibration == "none" or not any(l != IGNORE for e in val for l in e.labels):
        cfg.calibration = {"method": "none" if s.calibration == "none" else "none (no labelled validation word)"}
        return
    words, targets = [list(e.words) for e in val], [np.array(e.labels) for e in val]
    shares = PAPER_SHARES if s.calibration == "paper" else None
    report = {"method": s.calibration, "fitted_on": f"{len(val)} validation texts",
              "target_shares": dict(zip(LABELS, np.round(shares if shares else label_shares(targets, len(LABELS)),
                                                         4).tolist())),
              "label_shares": dict(zip(LABELS, label_shares(targets, len(LABELS)).round(4).tolist()))}
    # type_bias goes with smoothing_window (the word head; a fine-tuned model's token head), token_head_type_bias
    # with a frozen model's token head and its own window
    heads = [("word_head", True, "type_bias", "smoothing_window"),
             ("token_head", False, "token_head_type_bias", "token_head_smoothing_window")] \
        if fitted.word_head is not None else [("token_head", False, "type_bias", "smoothing_window")]
    for name, use_word_head, key, window_key in heads:
        logits = classifier_of(fitted, s, use_word_head).word_logits(words)
        window = int(getattr(cfg, window_key, 1))
        bias = fit_prior_bias(logits, targets, window, shares=shares)
        keep = [t != IGNORE for t in targets]
        y = np.concatenate(targets)[np.concatenate(keep)]

        def f1(b):
            pred = np.concatenate([smooth_probs(softmax(l + b), window).argmax(-1)[k] for l, k in zip(logits, keep)])
            return classification_metrics(y, pred)["macro_f1"]

        zero = np.zeros(len(LABELS))
        setattr(cfg, key, [round(float(b), 6) for b in bias])
        report[name] = {"bias": dict(zip(LABELS, [round(float(b), 4) for b in bias])), "window": window,
                        "val_shares_before": dict(zip(LABELS, predicted_shares(logits, zero, window, len(LABELS),
                                                                               keep).round(4).tolist())),
                        "val_shares_after": dict(zip(LABELS, predicted_shares(logits, bias, window, len(LABELS),
                                                                              keep).round(4).tolist())),
                        "val_macro_f1_before": round(f1(zero), 4), "val_macro_f1_after": round(f1(bias), 4)}
    cfg.calibration = report


def classifier_of(fitted: Fitted, settings: TrainSettings, word_head: bool = True) -> GestureTypeClassifier:
    return GestureTypeClassifier(fitted.model, fitted.tokenizer, settings.device, max_tokens=settings.max_tokens,
                                 word_head=fitted.word_head if word_head else None)


def classifier_test_metrics(clf: GestureTypeClassifier, texts: list[TextExample]) -> dict:
    """Test metrics with the model's window and without it."""
    raw = clf.word_probs([list(e.words) for e in texts], smooth=False)
    labels = [e.labels for e in texts]
    out = {}
    for name, w in (("window", clf.window), ("no_window", 1)):
        y, p = labelled(labels, [smooth_probs(r, w) for r in raw])
        out[name] = classification_metrics(y, p.argmax(-1) if len(p) else np.zeros(0, int))
    return out


def train_classifier(corpus, out, *, encoder=None, settings: TrainSettings = TrainSettings(),
                     augmentation: Augmentation = Augmentation(), window="auto",
                     data: DataSettings = DataSettings(), overwrite: bool = False, config: dict | None = None) -> dict:
    """Train, test and save the gesture-type classifier; returns metrics.json's content."""
    window_candidates(window)  # fails early on a bad value
    check_can_write(out, overwrite, {"corpus": corpus})  # before minutes of training, not after
    settings = settings.resolved()
    examples = classifier_splits(load_examples(corpus, data), data)
    fitted, n_aug = fit_classifier(examples, encoder, settings, augmentation, window)
    _, _, test = parts(examples)
    test = [e for e in test if any(l != IGNORE for l in e.labels)]  # no labelled word: nothing to score it on
    r = fitted.result
    metrics = {"task": GESTURE_TYPE, "mode": settings.mode, "splits": split_counts(examples),
               "augmented_train_texts": n_aug, "train_label_counts": _label_counts(examples),
               "best_epoch": r.best_epoch, "val_macro_f1": r.best_val, "window": r.best_window,
               "window_candidates": list(window_candidates(window)), "history": r.history,
               "calibration": getattr(fitted.model.config, "calibration", {"method": "none"}),
               "test": classifier_test_metrics(classifier_of(fitted, settings), test) if test else None}
    if fitted.token_result is not None:  # what AutoModelForTokenClassification alone gives
        t = fitted.token_result
        metrics["token_head"] = {"best_epoch": t.best_epoch, "val_macro_f1": t.best_val, "window": t.best_window,
                                 "history": t.history,
                                 "test": classifier_test_metrics(classifier_of(fitted, settings, False), test)
                                 if test else None}
    corpus = corpus_path(corpus)
    args = {"task": GESTURE_TYPE, "corpus": str(corpus.resolve()), "encoder": resolve_encoder(encoder),
            "settings": asdict(settings), "augmentation": augmentation.as_dict(), "window": window,
            "data": asdict(data)}
    fitted.model.config.tgt_training = {k: v for k, v in args.items() if k != "corpus"}
    with artifact_writer(out, "train_classifier", inputs={"corpus": corpus}, config=config or args,
                         overwrite=overwrite) as w:
        fitted.save(w.path)
        w.write_json("training_args.json", args)
        w.write_json("metrics.json", metrics)
        w.write_json(SEGMENTS_FILE, segment_record(corpus, {e.id: " ".join(e.words) for e in examples
                                                           if e.split in ("train", "val")}, "train+val"))
        if metrics["test"]:
            plot_confusion(metrics["test"]["window"], w.file("confusion.png"), "test")
        plot_curves(r.history, w.file("curves.png"), "macro-F1")
        w.counts.update(texts=len(examples), train_texts=metrics["splits"]["train"], augmented=n_aug)
    return metrics


def _label_counts(examples) -> dict[str, int]:
    c = Counter(l for e in examples if e.split == "train" for l in e.labels if l != IGNORE)
    return {name: int(c.get(i, 0)) for i, name in enumerate(LABELS)}


def settings_from_dict(d: dict) -> TrainSettings:
    return TrainSettings(**{k: d[k] for k in TrainSettings.__dataclass_fields__ if k in d})
