"""The ingest driver's digest of its input folder (workers' hashes spilled to disk, a sorted walk) is
provenance.sha256_input of that folder, whatever the names and however the hashes arrived."""

import os
from types import SimpleNamespace

from tgt_dataset.ingest.stage import _HashSpill, folder_sha256
from tgt_dataset.provenance import sha256_file, sha256_input


def _tree(root):
    """Names whose sorted full paths differ from a naive recursive walk's order ("a.b" < "a/x" < "a0"),
    nesting, a stage file in a subfolder (left out), a symlinked file (in), a symlinked folder (not entered)."""
    for i, rel in enumerate(["a.b", "a/x", "a/y/z.json", "a0", "a-b/c", "b", "é/ü.json", "a/_stage.json", "deep/1/2/3/f"]):
        p = root / rel
        p.parent.mkdir(parents=True, exist_ok=True)
        p.write_text(f"file {i}")
    os.symlink(root / "b", root / "link_to_b")
    os.symlink(root / "a", root / "link_to_a")


def test_the_digest_equals_provenance_with_hashes_from_workers_and_without(tmp_path):
    root = tmp_path / "input"
    _tree(root)
    expected = sha256_input(root)
    # no worker hashes: every file is hashed by the walk
    assert folder_sha256(root, _HashSpill(root, tmp_path / "s1")) == expected
    # the workers' hashes, in two results, one folder split between them, one folder outside the input
    spill = _HashSpill(root, tmp_path / "s2")
    first = {str(root / "a"): {"x": sha256_file(root / "a/x")}, str(tmp_path): {"input": "not a file here"}}
    second = {str(root / "a"): {"y": "not used: y is a folder"}, str(root / "a/y"): {"z.json": sha256_file(root / "a/y/z.json")},
              str(root): {"a.b": sha256_file(root / "a.b"), "b": sha256_file(root / "b")},
              str(root / "é"): {"ü.json": sha256_file(root / "é/ü.json")}}
    for hashes in (first, second):
        result = SimpleNamespace(input_sha256=hashes)
        spill.add(result)
        assert result.input_sha256 == {}, "the result keeps no hashes once they are spilled"
    assert folder_sha256(root, spill) == expected


def test_the_workers_hashes_are_what_the_digest_uses(tmp_path):
    """A file a worker reported is not read again: a wrong reported hash changes the digest."""
    root = tmp_path / "input"
    _tree(root)
    spill = _HashSpill(root, tmp_path / "s")
    spill.add(SimpleNamespace(input_sha256={str(root / "a"): {"x": "0" * 64}}))
    assert folder_sha256(root, spill) != sha256_input(root)
