"""CLI handlers: `tgt train classifier`, `tgt train word-selector`, `tgt predict classifier`,
`tgt eval classifier`. Each turns the resolved config dict into typed arguments and prints one summary line
last."""

from __future__ import annotations

from dataclasses import dataclass, replace
from pathlib import Path
from typing import Literal

from tgt_dataset.artifacts import artifact_writer, check_can_write
from tgt_dataset.errors import TgtError
from tgt_dataset.params import Common, build_params
from tgt_dataset.text.encoder import resolve_device
from tgt_dataset.text.word_batches import split_words
from tgt_dataset.workspace import work_path

from .augment import Augmentation
from .loop import HEAD_LAYERS, TrainSettings
from .metrics import confusion_table, plot_confusion, report_table, shares_line
from .selector import train_word_selector
from .train import DataSettings, train_classifier

@dataclass(frozen=True)
class SplitOptions:
    by: str = "auto"  # classifier: auto | field | video | speaker | text; selector: paper | <those>
    fractions: tuple[float, float, float] = (0.8, 0.1, 0.1)  # train / val / test share when re-splitting
    sizes: tuple[int, int, int] = (1000, 112, 279)  # paper: the selector's train / val / test texts


@dataclass(frozen=True, kw_only=True)
class TextModelOptions(Common):
    """The keys `tgt train classifier` and `tgt train word-selector` share (their configs say what each means)."""

    corpus: str
    out: str
    encoder: str | None = None
    mode: str = "frozen"
    epochs: int | None = None
    lr: float | None = None
    batch_size: int | None = None
    weight_decay: float = 0.01
    patience: int = 4
    class_weights: str = "balanced"
    max_tokens: int = 256
    head_layers: tuple[int, ...] = HEAD_LAYERS
    sources: tuple[str, ...] = ()
    split: SplitOptions = SplitOptions()
    progress: bool = True


@dataclass(frozen=True, kw_only=True)
class ClassifierOptions(TextModelOptions):
    """configs/train_classifier.yaml."""

    preset: str = "default"  # tgt_dataset/presets.py fills the keys left None before the options are built
    window: int | Literal["auto"] | None = None
    calibration: str | None = None
    class_weights: str | None = None
    augmentation: Augmentation = Augmentation()
    uncovered: str = "ignore"


@dataclass(frozen=True, kw_only=True)
class SelectorOptions(TextModelOptions):
    """configs/train_word_selector.yaml."""

    preset: str = "default"  # tgt_dataset/presets.py fills aligner when None
    class_weights: str = "none"
    texts: str = "with_remark"
    threshold: float | Literal["auto"] = "auto"
    aligner: int | None = None
    split: SplitOptions = SplitOptions(by="paper")


def _settings(o: TextModelOptions) -> TrainSettings:
    return TrainSettings(mode=o.mode, epochs=o.epochs, lr=o.lr, batch_size=o.batch_size, weight_decay=o.weight_decay,
                         patience=o.patience, class_weights=o.class_weights, max_tokens=o.max_tokens,
                         head_layers=o.head_layers, seed=o.seed,
                         device=resolve_device(o.device), progress=o.progress).resolved()


def _data(o: TextModelOptions, uncovered: str = "ignore") -> DataSettings:
    return DataSettings(sources=o.sources, uncovered=uncovered, split_by=o.split.by, fractions=o.split.fractions,
                        sizes=o.split.sizes, seed=o.seed)


def train_classifier_command(cfg: dict) -> None:
    from tgt_dataset.presets import resolve

    cfg = resolve("train classifier", cfg)  # the preset's window, calibration, class_weights where null (recorded)
    o = build_params(ClassifierOptions, cfg, "train classifier")
    augmentation = o.augmentation
    s = replace(_settings(o), calibration=o.calibration)
    m = train_classifier(o.corpus, o.out, encoder=o.encoder, settings=s, augmentation=augmentation,
                         window=o.window, data=_data(o, o.uncovered), overwrite=o.overwrite, config=cfg)
    cal = m.get("calibration") or {}
    head = cal.get("word_head") or cal.get("token_head")
    if head:  # what the prior calibration did on validation (training/calibrate.py)
        def fmt(d):
            return " ".join(f"{k} {v:.2f}" for k, v in d.items())
        print(f"calibrated ({cal['method']}) to {fmt(cal['target_shares'])} (validation labels "
              f"{fmt(cal['label_shares'])}): predicted on validation "
              f"{fmt(head['val_shares_before'])} -> {fmt(head['val_shares_after'])}; val macro-F1 "
              f"{head['val_macro_f1_before']:.3f} -> {head['val_macro_f1_after']:.3f}")
    test = m["test"]
    score = (f"test macro-F1 {test['window']['macro_f1']:.3f} (no window {test['no_window']['macro_f1']:.3f})"
             if test else "no test split")
    print(f"classifier {o.out}: {score}, val {m['val_macro_f1'] or 0:.3f}, window {m['window']}, "
          f"{m['splits']['train']} train texts x{augmentation.factor}, {s.mode}, best epoch {m['best_epoch']}")


def train_word_selector_command(cfg: dict) -> None:
    from tgt_dataset.presets import resolve

    cfg = resolve("train word-selector", cfg)  # the preset's aligner where null (recorded)
    o = build_params(SelectorOptions, cfg, "train word-selector")
    s = _settings(o)
    m = train_word_selector(o.corpus, o.out, encoder=o.encoder, settings=s, data=_data(o), texts=o.texts,
                            threshold=o.threshold, overwrite=o.overwrite, config=cfg, aligner=o.aligner)
    t = m["test"]
    score = f"test F1 {t['f1']:.3f} AP {t['average_precision']:.3f}" if t else "no test split"
    sp = m["splits"]
    print(f"word selector {o.out}: {score} (threshold {m['threshold']:.2f}), "
          f"{sp['train']}/{sp['val']}/{sp['test']} texts, {s.mode}")


def _selector_path(spec, work) -> Path | None:
    if spec in (None, "", "null", "none"):
        return None
    if spec == "auto":
        p = work_path(work, "word_selector")
        return p if (p / "config.json").is_file() else None
    p = Path(spec)
    if not (p / "config.json").is_file():
        raise TgtError(f"word_selector={spec}: not a model folder (no config.json)")
    return p


@dataclass(frozen=True, kw_only=True)
class PredictOptions(Common):
    """configs/predict_classifier.yaml."""

    model: str
    text: str
    word_selector: str | None = "auto"
    window: int | None = None


def predict_command(cfg: dict) -> None:
    from tgt_dataset.text.model_folder import load_classifier, load_word_selector

    o = build_params(PredictOptions, cfg, "predict classifier")
    device = resolve_device(o.device)
    words = split_words(o.text)
    if not words:
        raise TgtError("text has no words")
    clf = load_classifier(o.model, device, o.window)
    pred = clf.predict_words(words)
    sp = _selector_path(o.word_selector, o.work)
    scores = load_word_selector(sp, device).score_words(words) if sp else None
    width = max(len(w) for w in words) + 2
    head = f"{'word'.ljust(width)}{'type':<12}" + "".join(f"{l:>12}" for l in clf.labels)
    print(head + (f"{'selector':>10}" if scores is not None else ""))
    for i, (w, (t, p)) in enumerate(zip(words, pred)):
        line = f"{w.ljust(width)}{t:<12}" + "".join(f"{p[l]:>12.3f}" for l in clf.labels)
        print(line + (f"{scores[i]:>10.3f}" if scores is not None else ""))
    counts = {l: sum(t == l for t, _ in pred) for l in clf.labels}
    print(f"{len(words)} words: " + ", ".join(f"{l} {n}" for l, n in counts.items()))


def _ablation_table(rows: list[dict], window: int) -> str:
    seeds = rows[0].get("seeds", 1) if rows else 1
    lines = [f"{'mode':<10}{'augmentation':<14}{f'window {window}':>14}{'no window':>14}  source"
             + (f" (mean +- sd over {seeds} seeds)" if seeds > 1 else "")]
    for r in rows:
        aug = f"x{r['augmentation']}" if r["augmentation"] > 1 else "off"
        if r["window"] is None:
            lines.append(f"{r['mode']:<10}{aug:<14}{'-':>14}{'-':>14}  skipped (CPU; ablation_finetune=true runs it)")
            continue

        def cell(key):
            return f"{r[key]:.3f}" + (f" +-{r[key + '_sd']:.3f}" if seeds > 1 else "")

        t = f", trained in {r['train_s']:.0f} s" if r.get("train_s") else ""
        lines.append(f"{r['mode']:<10}{aug:<14}{cell('window'):>14}{cell('no_window'):>14}  {r['source']}{t}")
    return "\n".join(lines)


def unseen_line(u: dict) -> str:
    """The classifier's figures on words never seen in training, beside the baselines, on one line."""
    head = f"unseen words (in no training or validation text): {u['words']} labelled words, {u['distinct']} distinct"
    if not u["words"]:
        return head
    f1 = {k: u[k]["macro_f1"] for k in ("ours", "majority", "bow_logreg")}
    per = " ".join(f"{c} {v['f1']:.3f}" for c, v in u["ours"]["per_class"].items())
    return (f"{head}: macro-F1 ours {f1['ours']:.3f} majority {f1['majority']:.3f} bow-logreg {f1['bow_logreg']:.3f}; "
            f"accuracy ours {u['ours']['accuracy']:.3f} bow-logreg {u['bow_logreg']['accuracy']:.3f}; ours per class {per}")


def selector_unseen_line(u: dict) -> str:
    head = (f"word selector on unseen words (in no training or validation text): {u['words']} words, "
            f"{u['distinct']} distinct, {u['positives']} representative")
    if not u["words"]:
        return head
    o, p = u["ours"], u["word_prior"]
    return (f"{head}: F1 {o['f1']:.3f} AP {o['average_precision']:.3f} (recall {o['recall']:.3f}); "
            f"word-prior baseline F1 {p['f1']:.3f} AP {p['average_precision']:.3f} (recall {p['recall']:.3f})")


@dataclass(frozen=True, kw_only=True)
class EvalClassifierOptions(Common):
    """configs/eval_classifier.yaml."""

    model: str
    corpus: str
    out: str | None
    train_corpus: str | None = None
    encoder: str | None = None
    split: str = "auto"
    ablation: bool = True
    ablation_finetune: bool | Literal["auto"] = "auto"
    finetune_max_words: int = 2000
    ablation_seeds: int = 1
    word_selector: str | None = "auto"
    progress: bool = True


def eval_classifier_command(cfg: dict) -> None:
    from .evaluate import evaluate_classifier, evaluate_word_selector

    o = build_params(EvalClassifierOptions, cfg, "eval classifier")
    sp = _selector_path(o.word_selector, o.work)
    if o.out:  # before the evaluation and its ablations, not after
        check_can_write(o.out, o.overwrite, {"model": o.model, "corpus": o.corpus, "train_corpus": o.train_corpus,
                                             "word_selector": sp})
    device = resolve_device(o.device)
    r = evaluate_classifier(o.model, o.corpus, train_corpus=o.train_corpus, encoder=o.encoder, split=o.split,
                            ablation=o.ablation, finetune_ablation=o.ablation_finetune,
                            finetune_max_words=o.finetune_max_words, ablation_seeds=o.ablation_seeds, device=device,
                            progress=o.progress)
    if sp:
        r["word_selector"] = evaluate_word_selector(sp, o.corpus, device=device)
    ours = r["ours"]["window"]
    print(f"evaluated {r['model']} on {r['corpus']} (split {r['split']}: {r['texts']} texts, "
          f"{ours['n_words']} labelled words; trained on {r['train_corpus']}); window {r['window']}")
    print(report_table(ours))
    print(confusion_table(ours))
    print(f"without the window: macro-F1 {r['ours']['no_window']['macro_f1']:.3f}")
    if r["token_head"]:
        th = r["token_head"]
        print(f"token head alone (the transformers-only path): macro-F1 {th['window']['macro_f1']:.3f} "
              f"(no window {th['no_window']['macro_f1']:.3f})")
    b = r["baselines"]
    print(f"baselines on the same words: majority ({r['majority_label']}) macro-F1 {b['majority']['macro_f1']:.3f}; "
          f"bow-logreg (window {r['paper_window']}) macro-F1 {b['bow_logreg']['macro_f1']:.3f}")
    print(shares_line(ours, {"bow-logreg": b["bow_logreg"]}))
    print(unseen_line(r["unseen"]))
    if r["ablation"]:
        print("ablation (macro-F1):")
        print(_ablation_table(r["ablation"], r["paper_window"]))
    if "word_selector" in r:
        ws = r["word_selector"]
        sel = ws["ours"]
        extra = (f"; word-prior baseline F1 {ws['word_prior']['f1']:.3f} AP {ws['word_prior']['average_precision']:.3f}"
                 if "word_prior" in ws else "")
        print(f"word selector {ws['model']} ({ws['texts']} texts, prevalence {sel['prevalence']:.3f}): "
              f"F1 {sel['f1']:.3f} AP {sel['average_precision']:.3f} at threshold {sel['threshold']:.2f}{extra}")
        if "unseen" in ws:
            print(selector_unseen_line(ws["unseen"]))
    if o.out:
        with artifact_writer(o.out, "eval_classifier", inputs={"model": o.model, "corpus": o.corpus},
                             config=cfg, overwrite=o.overwrite) as w:
            w.write_json("report.json", r)
            plot_confusion(ours, w.file("confusion.png"), "evaluation")
    print(f"macro-F1 {ours['macro_f1']:.3f} majority {b['majority']['macro_f1']:.3f} "
          f"bow-logreg {b['bow_logreg']['macro_f1']:.3f}")
