"""`tgt study export`: a rating study ready for MTurk (docs/study.md).

The study folder: `hit.html` (the page with `${session_id}` / `${pages}` placeholders, for an MTurk project
layout), `input.csv` (one row per session: a HIT), `media/<stimulus>.mp4` (blinded names, no metadata), `preview/`
(the page filled per session, for local use), `question/<session>.xml` (HTMLQuestion for CreateHIT), README.md;
and `private/`: `key.json` (the design: which stimulus is which system, the attention checks' answers) and
`stimuli.csv` (the key as a table with each stimulus's mean arm angular velocity). Upload `media/` only; never
`private/`.
"""

from __future__ import annotations

import csv
import io
import logging
import tempfile
from pathlib import Path

import numpy as np

from annotation.hit import join_url
from annotation.hit_page import html_question
from tgt_dataset.safe_ids import id_path
from tgt_dataset.write_errors import write_sound

from .design import build_design, session_duration
from .page import page_options, render_page, safe_json
from .render import Camera, fit_frames, on_figure, write_stimulus

log = logging.getLogger(__name__)


def session_pages(key: dict, session: dict, media_base_url: str, prefix: str = "") -> list[dict]:
    """The `pages` cell of a session: the pages in order, each with its stimuli's video URLs in order."""
    return [{"page": p["page"], "stimuli": [{"id": s, "video": prefix + join_url(media_base_url, f"media/{s}.mp4")}
                                             for s in p["stimuli"]]} for p in session["pages"]]


def input_csv(key: dict, media_base_url: str) -> str:
    buf = io.StringIO()
    w = csv.writer(buf, quoting=csv.QUOTE_MINIMAL, lineterminator="\n")
    w.writerow(["session_id", "pages"])
    for s in key["sessions"]:
        w.writerow([s["session"], safe_json(session_pages(key, s, media_base_url))])
    return buf.getvalue()


def mean_arm_angular_velocity(motion: np.ndarray, fps: float) -> float:
    from evaluation.metrics import arm_angular_velocity

    return float(np.mean(arm_angular_velocity(motion, fps))) if len(motion) > 1 else float("nan")


def stimulus_motion(key: dict, sid: str, motions: dict[str, list[np.ndarray]], index: dict[str, int],
                    fps: float) -> np.ndarray:
    """What a stimulus shows, on the study figure and as long as its item's speech."""
    st = key["stimuli"][sid]
    item = key["items"][index[st["item"]]]
    n = max(2, int(round(float(item["duration"]) * fps)))
    m = motions[st["system"]][index[st["source_item"]]]
    if st["kind"] == "mismatch" and len(m) < n:  # another item's motion, looped to this item's length
        m = np.concatenate([m] * int(np.ceil(n / len(m))))
    return fit_frames(on_figure(m), n)


def write_study(writer, key: dict, motions: dict[str, list[np.ndarray]], speech: dict[str, tuple], fps: float,
                camera: Camera, audio: bool, media_base_url: str) -> dict:
    """Render every stimulus, write the worker-facing files and the private key into an open artifact writer."""
    from tqdm import tqdm

    index = {it["id"]: k for k, it in enumerate(key["items"])}
    media = writer.path / "media"
    media.mkdir(parents=True, exist_ok=True)
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        wavs = {}
        if audio:
            for item_id, (data, sr) in speech.items():
                if data is not None and sr:
                    wavs[item_id] = Path(tmp) / f"{index[item_id]}.wav"
                    write_sound(wavs[item_id], np.asarray(data, np.float32), int(sr))
        sids = sorted(key["stimuli"])
        for sid in tqdm(sids, desc="stimuli", unit="video", disable=len(sids) < 5):
            st = key["stimuli"][sid]
            m = stimulus_motion(key, sid, motions, index, fps)
            mp4 = id_path(media, sid, ".mp4", where=writer.path / "private" / "key.json", what="stimulus id")
            if key.get("figure") == "robot":  # what the robot does with it (robot_figure.py); its speed is shown
                from .robot_render import write_robot_stimulus

                m = write_robot_stimulus(mp4, m, fps, wav=wavs.get(st["item"]), camera=camera,
                                         overlay=st["overlay"], overlay_from=0.5)
            else:
                write_stimulus(mp4, m, fps, len(m), wav=wavs.get(st["item"]), camera=camera,
                               overlay=st["overlay"], overlay_from=0.5)
            st["arm_angular_velocity"] = round(mean_arm_angular_velocity(m, fps), 6)
            rows.append({"stimulus": sid, **{k: st[k] for k in ("item", "system", "kind", "source_item")},
                         "expected": "" if st["expected"] is None else st["expected"],
                         "arm_angular_velocity": st["arm_angular_velocity"]})
    question = key["question_text"]
    opts = page_options(key)
    writer.file("hit.html").write_text(render_page(key["design"], question, options=opts))
    writer.file("input.csv").write_text(input_csv(key, media_base_url))
    for s in key["sessions"]:
        # previews sit one folder down, so relative media paths need ../
        pages = session_pages(key, s, media_base_url, "" if media_base_url else "../")
        writer.file(f"preview/{s['session']}.html").write_text(
            render_page(key["design"], question, {"session_id": s["session"], "pages": safe_json(pages)},
                        options=opts))
        writer.file(f"question/{s['session']}.xml").write_text(html_question(render_page(
            key["design"], question, {"session_id": s["session"],
                                      "pages": safe_json(session_pages(key, s, media_base_url))},
            options=opts)))
    for s in key["sessions"]:
        s["watch_seconds"] = round(session_duration(key, s), 3)
    writer.write_json("private/key.json", key)
    import pandas as pd

    buf = io.StringIO()
    pd.DataFrame(rows).to_csv(buf, index=False)
    writer.file("private/stimuli.csv").write_text(buf.getvalue())
    writer.file("README.md").write_text(readme(key, media_base_url))
    counts = {"items": len(key["items"]), "systems": len(key["systems"]), "stimuli": len(key["stimuli"]),
              "pages": len(key["pages"]), "sessions": len(key["sessions"])}
    writer.counts.update(counts)
    return counts


def readme(key: dict, media_base_url: str) -> str:
    n_check = sum(1 for p in key["pages"].values() if p["kind"] == "check")
    return "\n".join([
        f"# Rating study ({key['design']}): {key['question']}", "",
        f"{len(key['items'])} speech items, {len(key['systems'])} systems, {len(key['stimuli'])} stimuli, "
        f"{len(key['pages'])} pages ({n_check} attention-check pages), {len(key['sessions'])} sessions (HITs)."
        + (" Every system is drawn on the robot figure: its motion as the robot's joints play it."
           if key.get("figure") == "robot" else ""), "",
        *([("Answers: five levels (left / right clearly or slightly better, they are equal)" + (
            ", with the reasons " + ", ".join(r["value"] for r in key["reasons"]) if key.get("reasons") else "")
            + "." if key.get("answers") == "five" else "Answers: left / no preference / right."), ""]
          if key["design"] == "pairwise" else []),
        "- `hit.html`: paste into an MTurk project's Design Layout (source view); `${session_id}` and `${pages}` "
        "are the columns of `input.csv`.",
        "- `input.csv`: the batch input, one row per session (the same pages in its own order). Set the "
        "assignments per HIT so that every session gets the same number of raters.",
        "- `media/`: the stimulus videos (blinded names). " + (
            f"Upload them to {media_base_url}." if media_base_url else
            "URLs are relative: upload `media/` and export again with media_base_url=<its URL>."),
        "- `preview/<session>.html`: open locally to try a session; without `turkSubmitTo` the answer is shown "
        "instead of posted.",
        "- `private/`: the key (which stimulus is which system, the attention checks' answers). **Never upload "
        "it**; `tgt study import` and `tgt study analyze` read it.", ""])


def export(o, writer, specs, items, segments, corpus, design: str, question: str, qtext: str, checks,
           sessions: int, seed: int, fps: float, camera: Camera, audio: bool, media_base_url: str, pairs=None,
           answers: str | None = None, reasons: bool | None = None, figure: str = "avatar") -> dict:
    from .systems import produce

    motions = produce(o, specs, items, segments, corpus, fps, seed)
    item_rows = [{"id": it.id, "text": it.text, "duration": round(it.duration, 3)} for it in items]
    key = build_design(design, question, qtext, item_rows, [s.name for s in specs], checks, sessions, seed,
                       pairs=pairs, answers=answers, reasons=reasons)
    key["fps"] = fps
    key["figure"] = figure
    speech = {it.id: (it.audio, it.sample_rate) for it in items}
    return write_study(writer, key, motions, speech, fps, camera, audio, media_base_url)
