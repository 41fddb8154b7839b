"""The dataset card (README.md with the Hugging Face YAML header) and the changelog of a release."""

from __future__ import annotations

SCHEMA = [
    ("gesture_id", "string", "`<segment>_<index>`"), ("segment_id", "string", "the clip"),
    ("video_id", "string", "the talk"), ("speaker", "string", ""),
    ("gesture_type", "ClassLabel", "Beat / Imagistic / No-Gesture"),
    ("start, end", "float32", "seconds in the video"), ("fps", "float32", "of `pose_3d`"),
    ("text", "string", "the clip's transcript"), ("words", "list of {word, start, end}", "words spoken during the gesture"),
    ("remark", "list of string", "representative words (Imagistic)"), ("concept", "string", "ground-truth concept (synthetic only)"),
    ("agreement", "float32", "annotator agreement of the consensus (NaN for ground truth)"),
    ("source", "string", "`ground_truth`, `crowd:<method>`, ..."),
    ("pose_3d", "Array3D (frames, 13, 3) float32", "canonical upper body, metres, +y up, +x speaker's left, root-relative"),
]


def dataset_card(rec: dict, citation: str, notes: str) -> str:
    s = rec["stats"]
    split_yaml = "\n".join(f"      - split: {k}\n        path: data/{k}-*.parquet" for k in sorted(rec["counts"]))
    lines = [
        "---", f"license: {rec['license']}", f"pretty_name: {rec['name']}", "task_categories:",
        "  - token-classification", "tags:", "  - gesture", "  - co-speech-gesture", "  - motion", "configs:",
        "  - config_name: default", "    data_files:", split_yaml, "---", "",
        f"# {rec['name']} {rec['version']}", "",
        "Co-speech gestures labelled Beat / Imagistic / No-Gesture with their representative words and 3D upper-body "
        "motion, built with the `tgt` toolkit (the TED Gesture-Type dataset of Teshima et al.).", "",
        "## Load", "```python", "import datasets", "ds = datasets.load_dataset('<this folder>')",
        "ds['train'].features['gesture_type'].names  # ['Beat', 'Imagistic', 'No-Gesture']", "```",
        "Or with the toolkit: `tgt_dataset.release.loader.GestureTypeDataset('<this folder>', split='train')` "
        "(a PyTorch dataset; `collate_padded` pads motions for a DataLoader).", "",
        "## Statistics", "", "| split | gestures |", "|---|---|",
        *[f"| {k} | {v} |" for k, v in sorted(rec["counts"].items())], "",
        f"{s['gestures']} gestures from {s['segments']} clips of {s['videos']} talks by {s['speakers']} speakers; "
        f"{s['frames']} frames of 3D motion; {s['representative_words']} representative words; gesture length "
        f"mean {s['gesture_seconds_mean']} s, median {s['gesture_seconds_median']} s.", "",
        "| type | count |", "|---|---|", *[f"| {t} | {n} |" for t, n in s["types"].items()], "",
        "## Schema", "", "| field | type | meaning |", "|---|---|---|",
        *[f"| {a} | {b} | {c} |" for a, b, c in SCHEMA], "",
        "## How it was made", "",
        "Poses from OpenPose 2D (or the synthetic corpus's simulated detector), cleaned and lifted to 3D with the "
        "Martinez et al. baseline trained on projected 3D motion; gesture spans, types and representative words from "
        "crowd workers aggregated by Dawid-Skene (or the synthetic ground truth); see `release.json` for the exact "
        "artifacts (each with its `_stage.json`: inputs with hashes, resolved configuration, versions, git commit).", "",
        "Artifacts included: " + ", ".join(f"`artifacts/{k}`" for k in sorted(rec["artifacts"])) + ". "
        "The TED Gesture-Type pickle (dict of 9 parallel lists, Kinect-25 skeletons at 25 fps) is `ted_gesture_type.pickle`.",
        "", "Integrity: `checksums.sha256` lists every file; `tgt release verify path=<this folder>` checks them.", "",
        "## Licence", "", f"`{rec['license']}`. TED talks themselves are CC BY-NC-ND 4.0; the synthetic corpus "
        "of `tgt synth` carries no third-party rights.", "",
    ]
    if notes:
        lines += ["## Notes", "", notes, ""]
    lines += ["## Citation", "", "```bibtex", citation.strip(), "```", ""]
    return "\n".join(lines)


def changelog(rec: dict, previous: list[dict]) -> str:
    lines = ["# Changelog", ""]
    prev = previous[-1] if previous else None
    lines += [f"## {rec['version']}", ""]
    if prev is None:
        lines.append("- First release.")
    else:
        for split in sorted(set(rec["counts"]) | set(prev.get("counts", {}))):
            a, b = prev.get("counts", {}).get(split, 0), rec["counts"].get(split, 0)
            if a != b:
                lines.append(f"- {split}: {a} -> {b} gestures")
        for t, n in rec["stats"]["types"].items():
            a = prev.get("stats", {}).get("types", {}).get(t, 0)
            if a != n:
                lines.append(f"- {t}: {a} -> {n}")
        if len(lines) == 4:
            lines.append("- Same counts as the previous release; artifacts rebuilt.")
    lines.append(f"- Counts: " + ", ".join(f"{k} {v}" for k, v in sorted(rec["counts"].items())))
    for p in reversed(previous):
        lines += ["", f"## {p['version']}", "", "- Counts: " + ", ".join(f"{k} {v}" for k, v in sorted(p["counts"].items()))]
    return "\n".join(lines) + "\n"
