"""The per-clip report of an ingest run: `report.parquet` (one row per clip, and one per unreadable file)
and a readable `report.md`."""

from __future__ import annotations

import json
from collections import Counter

import numpy as np
import pandas as pd

from tgt_dataset.input_guard import md_escape

REPORT_COLUMNS = ["segment", "video", "kept", "reasons", "flags", "notes", "frames", "words", "stats", "sources",
                  "error"]


def _json(stats: dict) -> str:
    def default(o):
        if isinstance(o, (np.integer,)):
            return int(o)
        if isinstance(o, (np.floating,)):
            return None if np.isnan(o) else float(o)
        if isinstance(o, np.ndarray):
            return o.tolist()
        return str(o)

    clean = {k: (None if isinstance(v, float) and v != v else v) for k, v in stats.items()}
    return json.dumps(clean, sort_keys=True, default=default)


def report_rows(results) -> list[dict]:
    rows = []
    for r in results:
        if r.error:
            rows.append({"segment": "", "video": r.job.video, "kept": False, "reasons": [f"error: {r.error}"],
                         "flags": [], "notes": [], "frames": 0, "words": 0, "stats": "{}",
                         "sources": [v for _, v in r.job.inputs], "error": r.error})
            continue
        for c in r.clips:
            rows.append({"segment": c.segment.id, "video": c.segment.video, "kept": bool(c.kept),
                         "reasons": list(c.reasons), "flags": list(c.flags), "notes": list(c.notes),
                         "frames": int(c.frames), "words": len(c.segment.words), "stats": _json(c.stats),
                         "sources": list(c.sources), "error": ""})
    return rows


def report_frame(rows: list[dict]) -> pd.DataFrame:
    df = pd.DataFrame(rows, columns=REPORT_COLUMNS)
    return df.astype({"kept": bool, "frames": "int64", "words": "int64"}) if len(df) else df


def report_markdown(rows: list[dict], *, source: str, input_path: str, reject: bool, cleaned: bool) -> str:
    kept = [r for r in rows if r["kept"]]
    errors = [r for r in rows if r["error"]]
    rejected = [r for r in rows if not r["kept"] and not r["error"]]
    e = md_escape  # what came from the files (paths, ids, notes, error messages) cannot format or break the page
    lines = [f"# Ingest report: {e(source)}", "", f"input: {e(input_path, None)}", "",
             f"- kept: {len(kept)} segment(s), {sum(r['frames'] for r in kept)} frames, "
             f"{sum(r['words'] for r in kept)} words",
             f"- rejected: {len(rejected)} clip(s); unreadable: {len(errors)} file(s)",
             f"- filters {'reject' if reject else 'only report (filters.reject=false)'}; "
             f"cleaning {'on' if cleaned else 'off'}", ""]
    counts = Counter(reason.split(":")[0] for r in rows for reason in r["flags"])
    if counts:
        lines += ["## Filters failed", "", "| filter | clips |", "|---|---|"]
        lines += [f"| {e(k)} | {v} |" for k, v in counts.most_common()]
        lines.append("")
    if errors:
        lines += ["## Unreadable files", ""] + [f"- {e(r['video'])}: {e(r['error'], None)}" for r in errors] + [""]
    lines += ["## Clips", "", "| segment | kept | frames | words | filters failed | notes |",
              "|---|---|---|---|---|---|"]
    for r in rows:
        if r["error"]:
            continue
        lines.append(f"| {e(r['segment'])} | {'yes' if r['kept'] else 'no'} | {r['frames']} | {r['words']} | "
                     f"{e('; '.join(r['flags']), None) or '-'} | {e('; '.join(r['notes']), None) or '-'} |")
    return "\n".join(lines) + "\n"
