"""`tgt release lifter=auto` (the default) ships the lifter whose 3D the corpus carries, found through the
corpus's provenance and checked by its sha256: the packaged default lifter too, which a workspace that never
trained one used to leave out of its release."""

from __future__ import annotations

import logging
import shutil

from tests.release.chains import lift_and_aggregate
from tgt_dataset.artifacts import artifact_writer
from tgt_dataset.cli import run
from tgt_dataset.corpus import write_corpus
from tgt_dataset.lifting.packaged import packaged_lifter_dir
from tgt_dataset.testing import tiny_corpus_data


def _lifted_and_annotated(root, lifter):
    """ingest -> lift (with `lifter`, recorded as `tgt lift` records it) -> annotate aggregate."""
    data = tiny_corpus_data(videos=2)
    with artifact_writer(root / "corpus", "ingest", config={"source": "openpose"}) as w:
        write_corpus(w, data)
    return lift_and_aggregate(root, root / "corpus", lifter, method="dawid_skene")


def test_a_corpus_lifted_by_the_packaged_lifter_releases_it(tmp_path):
    work = tmp_path / "w"
    corpus = _lifted_and_annotated(tmp_path, packaged_lifter_dir())
    run(["release", f"work={work}", f"corpus={corpus}", "version=1.0.0"])
    shipped = work / "releases" / "1.0.0" / "artifacts" / "lifter"
    assert (shipped / "model.pt").read_bytes() == (packaged_lifter_dir() / "model.pt").read_bytes()
    assert (shipped / "lifter.json").is_file()
    run(["release", "verify", f"path={work}/releases/1.0.0"])


def test_a_lifter_changed_since_it_lifted_is_not_shipped_for_it(tmp_path, caplog):
    work = tmp_path / "w"
    lifter = tmp_path / "my_lifter"
    shutil.copytree(packaged_lifter_dir(), lifter)
    corpus = _lifted_and_annotated(tmp_path, lifter)
    (lifter / "lifter.json").write_text((lifter / "lifter.json").read_text().replace("{", '{"retrained": 1, ', 1))
    with caplog.at_level(logging.INFO):
        run(["release", f"work={work}", f"corpus={corpus}", "version=1.0.0"])
    assert not (work / "releases" / "1.0.0" / "artifacts" / "lifter").exists()
    assert "changed since it lifted" in caplog.text
    # a workspace lifter is shipped instead, with a warning that says why
    shutil.copytree(packaged_lifter_dir(), work / "models" / "lifter")
    caplog.clear()
    with caplog.at_level(logging.INFO):
        run(["release", f"work={work}", f"corpus={corpus}", "version=1.0.1"])
    assert (work / "releases" / "1.0.1" / "artifacts" / "lifter" / "model.pt").is_file()
    assert any(r.levelno == logging.WARNING and "workspace's lifter" in r.getMessage() for r in caplog.records)
