"""The corpus chain the release tests build by hand, as `tgt lift` and `tgt annotate aggregate` record it:
a lift link (inputs corpus and lifter) over an ingested corpus, then an aggregate link whose gestures are the
lifted corpus's with a crowd source."""

from __future__ import annotations

from dataclasses import replace

from tgt_dataset.artifacts import artifact_writer
from tgt_dataset.corpus import gestures_frame, read_corpus, write_overlay


def lift_and_aggregate(root, base, lifter, *, method: str, lift_config: dict | None = None,
                       counts: dict | None = None):
    """root/corpus3d (lifted by `lifter`) and root/annotated (aggregated by `method`) over `base`; -> annotated."""
    parent = read_corpus(base)
    with artifact_writer(root / "corpus3d", "lift", inputs={"corpus": parent.path, "lifter": lifter},
                         config=lift_config) as w:
        write_overlay(w, parent)
    lifted = read_corpus(root / "corpus3d")
    with artifact_writer(root / "annotated", "annotate_aggregate", inputs={"corpus": lifted.path},
                         config={"method": method}) as w:
        write_overlay(w, lifted)
        w.write_table("gestures", gestures_frame([replace(g, source=f"crowd:{method}") for g in lifted.gestures()]))
        w.counts.update(counts or {})
    return root / "annotated"
