"""The motions a study compares: per speech item (a held-out corpus segment, or a text) and per system.

Systems are produced the way `tgt eval motion` produces them (evaluation/stage.py): the
segment's true 3D for `ground_truth`; the generator (load_generator) on the segment's own speech for `ours`,
`ours_paper` (preset=paper), `random` and `robot`, after the same held-out check (no library or model may have
seen a studied segment). Any other system is `name=<folder>`: `tgt generate` outputs, one per item, in
`<folder>/<item id>/` (or the folder itself when the study has one item), read from their motion.npz; or BVH files
or `.npy` joint arrays, one per item or per take (evaluation/external.py, the GENEA submission forms).
"""

from __future__ import annotations

import logging
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from tgt_dataset.errors import InputError, TgtError
from tgt_dataset.safe_ids import id_path

log = logging.getLogger(__name__)

GENERATED = ("ours", "ours_paper", "random", "robot")
BASELINES = ("yoon2019", "gesticulator")  # `tgt train baseline` models (training/motion_baselines.py)
BUILT_IN = ("ground_truth",) + GENERATED + BASELINES


@dataclass
class Item:
    """One speech item: the page of a parallel study (or the pages of one pair in a pairwise study)."""

    id: str
    text: str
    duration: float
    audio: np.ndarray | None
    sample_rate: int
    words: list = field(default_factory=list)


@dataclass(frozen=True)
class SystemSpec:
    name: str
    folder: Path | None = None  # `tgt generate` outputs (None: a built-in system)


def parse_systems(values) -> list[SystemSpec]:
    """`[ground_truth, ours, mine:/path/to/outputs]` (or `mine=<path>`, or a bare path named after its folder) ->
    specs (names unique, built-ins known)."""
    if isinstance(values, str):
        values = [v for v in values.strip("[]").split(",") if v.strip()]
    out, seen = [], set()
    for v in values or []:
        v = str(v).strip()
        if "=" in v or ":" in v:
            name, _, folder = v.partition("=" if "=" in v else ":")
        elif "/" in v:
            name, folder = Path(v).name, v
        else:
            name, folder = v, ""
        name = name.strip()
        if not name:
            raise TgtError(f"study export: empty system name in systems={list(values)}")
        if name in seen:
            raise TgtError(f"study export: system {name!r} is listed twice")
        seen.add(name)
        if folder:
            out.append(SystemSpec(name, Path(folder.strip())))
        elif name in BUILT_IN:
            out.append(SystemSpec(name))
        else:
            raise TgtError(f"study export: unknown system {name!r}; expected {', '.join(BUILT_IN)} or "
                           "name:<folder of BVH, .npy or `tgt generate` outputs>")
    if len(out) < 2:
        raise TgtError(f"study export: a study compares at least two systems, got {[s.name for s in out]}")
    return out


def corpus_items(corpus, audio_dir, split: str, n: int, seed: int, target_s: float | None = None) -> list:
    """n held-out segments (seeded choice, in corpus order) that have 3D motion and their own speech;
    target_s: the n whose duration is nearest to it (the paper's clips of about 10 s; seeded among equals)."""
    from evaluation.stage import eval_segments, segment_speech

    segs = eval_segments(corpus, split, 0)
    with_speech = [s for s in segs
                   if audio_dir and id_path(audio_dir, s.video, ".wav", where=audio_dir, what="video id").is_file()]
    if not with_speech:
        raise TgtError(f"{corpus.path}: no {split!r} segment has its speech in {audio_dir} (<video>.wav); "
                       "set audio_dir=<folder of the talks' WAVs>")
    if n > len(with_speech):
        raise TgtError(f"{corpus.path}: {n} segments asked for, only {len(with_speech)} {split!r} segments have "
                       "3D motion and speech")
    if target_s is None:
        pick = sorted(np.random.default_rng(seed).choice(len(with_speech), size=n, replace=False))
    else:
        order = np.random.default_rng(seed).permutation(len(with_speech))
        near = sorted(order, key=lambda i: abs(float(with_speech[int(i)].duration) - float(target_s)))
        pick = sorted(int(i) for i in near[:n])
    items, segments = [], []
    for i in pick:
        seg = with_speech[int(i)]
        audio, sr, words = segment_speech(audio_dir, seg)
        items.append(Item(seg.id, seg.text, float(len(audio) / sr), audio, int(sr), list(words)))
        segments.append(seg)
    return items, segments


def text_items(texts: list[str], tts) -> list[Item]:
    out = []
    for k, text in enumerate(texts):
        s = tts.synthesize(text)
        out.append(Item(f"text{k:02d}", text, float(s.duration), s.audio, int(s.sample_rate), list(s.words)))
    return out


def generate_folder_motion(folder: Path, item: Item, n_items: int) -> tuple[np.ndarray, float]:
    """One system's motion for an item from a folder of `tgt generate` outputs."""
    from annotation.hit import safe_name

    cands = [folder / safe_name(item.id), id_path(folder, item.id, where=folder, what="item id")]
    cands += [folder] if n_items == 1 else []
    for c in cands:
        f = c / "motion.npz"
        if f.is_file():
            from evaluation.external import read_generated

            return read_generated(f)
    raise InputError(folder, f"no `tgt generate` output for item {item.id!r} (expected "
                     f"{folder / safe_name(item.id) / 'motion.npz'})")


def produce(o, specs: list[SystemSpec], items: list[Item], segments: list | None, corpus, fps: float,
            seed: int) -> dict[str, list[np.ndarray]]:
    """{system: [motion per item]} at `fps` (generate folders at another rate are resampled); `o`: the
    generator's inputs and settings (library_build.generate_stage.GeneratorOptions)."""
    names = [s.name for s in specs]
    out: dict[str, list[np.ndarray]] = {}
    generated = [n for n in names if n in GENERATED]
    if "ground_truth" in names:
        if segments is None:
            raise TgtError("study export: ground_truth needs corpus segments (texts= have no true motion)")
        out["ground_truth"] = [corpus.pose(s.id, "3d").positions for s in segments]
    if generated:
        from library_build.generate import GeneratorConfig
        from library_build.generate_stage import config_from, default_robot_library, load_generator
        from library_build.heldout import check_held_out

        if segments is not None:
            check_held_out(corpus, [s.id for s in segments], {
                "libraries": ("libraries", o.libraries),
                "classifier": ("classifier", o.classifier if {"ours", "ours_paper"} & set(generated) else None),
                "word_selector": ("word_selector",
                                  o.word_selector if {"ours", "ours_paper"} & set(generated) else None)})
        if "robot" in generated and not o.robot_library and default_robot_library() is None:
            raise TgtError("study export: system robot needs robot_library=<gestureBot folder with tag_lab_word.txt> "
                           "(../shared/realdata/robot_library is absent)")
        base = config_from(o)
        configs = {"ours": base, "random": base, "robot": base,
                   "ours_paper": GeneratorConfig.preset_config("paper", fps=fps)}
        methods = tuple(sorted({{"ours_paper": "ours"}.get(s, s) for s in generated}))
        gen = load_generator(o.libraries, o.classifier, o.word_selector,
                             robot_library=o.robot_library, encoder=o.encoder, device="cpu",
                             tts=None, config=base, methods=methods)
        for n in generated:
            out[n] = []
        for k, item in enumerate(items):
            speech = gen.speak(audio=item.audio, sample_rate=item.sample_rate, words=item.words)
            analysis = gen.analyse(speech) if {"ours", "ours_paper"} & set(generated) else None
            for n in generated:
                method = {"ours_paper": "ours"}.get(n, n)
                m = gen.generate(method=method, seed=seed + k, speech=speech, config=configs[n], analysis=analysis)
                out[n].append(m.positions)
    baselines = [n for n in names if n in BASELINES]
    if baselines:  # the paper's comparison systems, on each item's speech (after the same held-out check)
        from training.motion_baselines import BaselineFolders, folder_of, load_systems, motion_at

        folders = getattr(o, "baselines", None) or BaselineFolders()
        models = load_systems(baselines, folders, getattr(o, "work", "./tgt-work"))
        if segments is not None:
            from library_build.heldout import check_held_out

            check_held_out(corpus, [s.id for s in segments],
                           {f"{b}_model": ("baseline", folder_of(folders, b, o.work)) for b in baselines})
        for b, model in models.items():
            out[b] = [motion_at(model, fps, item.audio, item.sample_rate, item.words, item.duration) for item in items]
    for s in specs:
        if s.folder is None:
            continue
        from evaluation.external import NpyLayout, SystemFolder

        folder = SystemFolder(s.name, s.folder, getattr(o, "npy", None) or NpyLayout(),
                              getattr(o, "bvh_unit", "auto"))
        motions = []
        for k, item in enumerate(items):
            seg = segments[k] if segments is not None else None
            # as long as the item's speech (a generator's trailing rest is kept: the stimulus cuts it)
            n = max(2, int(round(item.duration * fps)))
            motions.append(folder.motion(item.id, fps, n, video=seg.video if seg is not None else None,
                                         start=float(seg.start) if seg is not None else 0.0,
                                         single=len(items) == 1, keep_tail=True))
        out[s.name] = motions
    return {n: out[n] for n in names}
