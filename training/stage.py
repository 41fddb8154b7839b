"""CLI handlers: `tgt train classifier`, `tgt train word-selector`, `tgt predict classifier`,
`tgt eval classifier`. Each turns the resolved config dict into typed arguments and prints one summary line
last."""

from __future__ import annotations

from pathlib import Path

from tgt_dataset.artifacts import artifact_writer, check_can_write
from tgt_dataset.errors import TgtError
from tgt_dataset.text.encoder import resolve_device
from tgt_dataset.text.word_batches import split_words
from tgt_dataset.workspace import work_path

from .augment import Augmentation
from .loop import TrainSettings
from .metrics import confusion_table, plot_confusion, report_table
from .selector import train_word_selector
from .train import DataSettings, train_classifier

COMMON = {"work", "overwrite", "seed", "device", "workers", "log_level"}
TRAIN_KEYS = {"corpus", "out", "encoder", "mode", "epochs", "lr", "batch_size", "weight_decay", "patience",
              "class_weights", "max_tokens", "sources", "split", "progress"}
CLASSIFIER_KEYS = TRAIN_KEYS | {"window", "augmentation", "uncovered"}
SELECTOR_KEYS = TRAIN_KEYS | {"texts", "threshold"}
PREDICT_KEYS = {"model", "word_selector", "text", "window"}
EVAL_KEYS = {"model", "corpus", "train_corpus", "encoder", "split", "ablation", "ablation_finetune",
             "ablation_seeds", "finetune_max_words", "word_selector", "out", "progress"}


def _check(cfg: dict, keys: set, command: str) -> None:
    unknown = set(cfg) - keys - COMMON
    if unknown:
        raise TgtError(f"{command}: unknown option(s) {', '.join(sorted(unknown))}; "
                       f"accepted: {', '.join(sorted(keys))}")
    missing = keys - set(cfg)
    if missing:
        raise TgtError(f"{command}: missing option(s) {', '.join(sorted(missing))}")


def _settings(cfg: dict) -> TrainSettings:
    return TrainSettings(mode=str(cfg["mode"]), epochs=cfg["epochs"], lr=cfg["lr"], batch_size=cfg["batch_size"],
                         weight_decay=float(cfg["weight_decay"]), patience=int(cfg["patience"]),
                         class_weights=str(cfg["class_weights"]),
                         max_tokens=int(cfg["max_tokens"]), seed=int(cfg["seed"]),
                         device=resolve_device(cfg["device"]), progress=bool(cfg["progress"])).resolved()


def _data(cfg: dict, default_by: str) -> DataSettings:
    split = dict(cfg["split"] or {})
    unknown = set(split) - {"by", "fractions", "sizes"}
    if unknown:
        raise TgtError(f"split: unknown key(s) {', '.join(sorted(unknown))}; accepted: by, fractions, sizes")
    return DataSettings(sources=tuple(cfg["sources"] or ()), uncovered=str(cfg.get("uncovered", "ignore")),
                        split_by=str(split.get("by", default_by)),
                        fractions=tuple(float(x) for x in split.get("fractions", (0.8, 0.1, 0.1))),
                        sizes=tuple(int(x) for x in split.get("sizes", (1000, 112, 279))), seed=int(cfg["seed"]))


def train_classifier_command(cfg: dict) -> None:
    _check(cfg, CLASSIFIER_KEYS, "train classifier")
    aug = dict(cfg["augmentation"] or {})
    unknown = set(aug) - {"factor", "max_shift", "substitute_prob"}
    if unknown:
        raise TgtError(f"augmentation: unknown key(s) {', '.join(sorted(unknown))}")
    augmentation = Augmentation(factor=int(aug.get("factor", 6)), max_shift=int(aug.get("max_shift", 4)),
                                substitute_prob=float(aug.get("substitute_prob", 0.3)))
    s = _settings(cfg)
    window = "auto" if str(cfg["window"]) == "auto" else int(cfg["window"])
    m = train_classifier(cfg["corpus"], cfg["out"], encoder=cfg["encoder"], settings=s, augmentation=augmentation,
                         window=window, data=_data(cfg, "auto"), overwrite=bool(cfg["overwrite"]),
                         config=cfg)
    test = m["test"]
    score = (f"test macro-F1 {test['window']['macro_f1']:.3f} (no window {test['no_window']['macro_f1']:.3f})"
             if test else "no test split")
    print(f"classifier {cfg['out']}: {score}, val {m['val_macro_f1'] or 0:.3f}, window {m['window']}, "
          f"{m['splits']['train']} train texts x{augmentation.factor}, {s.mode}, best epoch {m['best_epoch']}")


def train_word_selector_command(cfg: dict) -> None:
    _check(cfg, SELECTOR_KEYS, "train word-selector")
    s = _settings(cfg)
    thr = cfg["threshold"]
    thr = "auto" if thr in (None, "auto") else float(thr)
    m = train_word_selector(cfg["corpus"], cfg["out"], encoder=cfg["encoder"], settings=s, data=_data(cfg, "paper"),
                            texts=str(cfg["texts"]), threshold=thr, overwrite=bool(cfg["overwrite"]), config=cfg)
    t = m["test"]
    score = f"test F1 {t['f1']:.3f} AP {t['average_precision']:.3f}" if t else "no test split"
    sp = m["splits"]
    print(f"word selector {cfg['out']}: {score} (threshold {m['threshold']:.2f}), "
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


def predict_command(cfg: dict) -> None:
    from tgt_dataset.text.model_folder import load_classifier, load_word_selector

    _check(cfg, PREDICT_KEYS, "predict classifier")
    device = resolve_device(cfg["device"])
    words = split_words(str(cfg["text"]))
    if not words:
        raise TgtError("text has no words")
    clf = load_classifier(cfg["model"], device, None if cfg["window"] is None else int(cfg["window"]))
    pred = clf.predict_words(words)
    sp = _selector_path(cfg["word_selector"], cfg["work"])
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


def eval_classifier_command(cfg: dict) -> None:
    from .evaluate import evaluate_classifier, evaluate_word_selector

    _check(cfg, EVAL_KEYS, "eval classifier")
    if cfg["out"]:
        check_can_write(cfg["out"], bool(cfg["overwrite"]))
    device = resolve_device(cfg["device"])
    af = cfg["ablation_finetune"]
    r = evaluate_classifier(cfg["model"], cfg["corpus"], train_corpus=cfg["train_corpus"], encoder=cfg["encoder"],
                            split=str(cfg["split"]), ablation=bool(cfg["ablation"]),
                            finetune_ablation="auto" if af == "auto" else bool(af),
                            finetune_max_words=int(cfg["finetune_max_words"]),
                            ablation_seeds=int(cfg["ablation_seeds"]), device=device,
                            progress=bool(cfg["progress"]))
    sp = _selector_path(cfg["word_selector"], cfg["work"])
    if sp:
        r["word_selector"] = evaluate_word_selector(sp, cfg["corpus"], device=device)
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
    print(unseen_line(r["unseen"]))
    if r["ablation"]:
        print("ablation (macro-F1):")
        print(_ablation_table(r["ablation"], r["paper_window"]))
    if "word_selector" in r:
        ws = r["word_selector"]
        o = ws["ours"]
        extra = (f"; word-prior baseline F1 {ws['word_prior']['f1']:.3f} AP {ws['word_prior']['average_precision']:.3f}"
                 if "word_prior" in ws else "")
        print(f"word selector {ws['model']} ({ws['texts']} texts, prevalence {o['prevalence']:.3f}): "
              f"F1 {o['f1']:.3f} AP {o['average_precision']:.3f} at threshold {o['threshold']:.2f}{extra}")
        if "unseen" in ws:
            print(selector_unseen_line(ws["unseen"]))
    if cfg["out"]:
        with artifact_writer(cfg["out"], "eval_classifier", inputs={"model": cfg["model"], "corpus": cfg["corpus"]},
                             config=cfg, overwrite=bool(cfg["overwrite"])) as w:
            w.write_json("report.json", r)
            plot_confusion(ours, w.file("confusion.png"), "evaluation")
    print(f"macro-F1 {ours['macro_f1']:.3f} majority {b['majority']['macro_f1']:.3f} "
          f"bow-logreg {b['bow_logreg']['macro_f1']:.3f}")
