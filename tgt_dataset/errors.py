"""User-facing errors: one line that names the file, the record and what was expected."""

from __future__ import annotations


class TgtError(Exception):
    """An error the CLI prints as one line (no traceback)."""


class InputError(TgtError):
    """Bad input: names the file, the record (row, frame, key) when known, and what was expected."""

    def __init__(self, path, what: str, record=None):
        self.path = str(path)
        self.what = what
        self.record = record
        where = f"{self.path}: record {record}" if record is not None else self.path
        super().__init__(f"{where}: {what}")

    def __reduce__(self):  # survives a process pool
        return (InputError, (self.path, self.what, self.record))


class ArtifactExistsError(TgtError):
    """A stage refuses to overwrite an artifact unless told to (overwrite=true)."""

    def __init__(self, path):
        self.path = str(path)
        super().__init__(f"{path} already exists; pass overwrite=true to replace it")

    def __reduce__(self):
        return (ArtifactExistsError, (self.path,))
