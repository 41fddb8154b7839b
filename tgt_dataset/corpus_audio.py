"""Where a corpus's speech is: video id -> its audio file, as the corpus records it. `tgt annotate export` (the
clips workers hear) and `tgt export beat` (the takes' WAVs) read it."""

from __future__ import annotations

import json
from pathlib import Path

from .errors import TgtError
from .provenance import STAGE_FILE
from .safe_ids import id_path, unsafe_reason


def stage_of(folder: Path) -> dict | None:
    """A folder's `_stage.json` as a dict, or None when it has none (or not a readable one)."""
    try:
        rec = json.loads((folder / STAGE_FILE).read_text())
    except (OSError, ValueError, RecursionError):
        return None
    return rec if isinstance(rec, dict) else None


def corpus_audio(corpus) -> dict[str, Path]:
    """video id -> its audio file, as the corpus records it (`audio.parquet` of each link of an overlay's chain,
    the nearest first); a corpus inside a `tgt synth` folder without one: that folder's `audio/<video>.wav`."""
    import pyarrow.parquet as pq

    out: dict[str, Path] = {}
    for d in corpus.chain:
        table = Path(d) / "audio.parquet"
        if not table.is_file():
            continue
        try:
            rows = pq.read_table(table, columns=["video", "file"]).to_pylist()
        except Exception as e:  # pyarrow raises several unrelated types for a corrupt table
            raise TgtError(f"{table}: not a readable audio table ({type(e).__name__}); expected columns video, file")
        for r in rows:
            v, rel = r.get("video"), r.get("file")
            if isinstance(v, str) and isinstance(rel, str) and unsafe_reason(rel, separators=True) is None:
                p = Path(d) / rel
                if p.is_file():
                    out.setdefault(v, p)
    base = Path(corpus.chain[-1])
    synth = base.parent
    if (stage_of(synth) or {}).get("stage") == "synth" and (synth / "audio").is_dir():
        for v in corpus.segments_df["video"].unique():
            if str(v) not in out:
                p = id_path(synth / "audio", str(v), ".wav", where=synth / "audio", what="video id")
                if p.is_file():
                    out[str(v)] = p
    return out
