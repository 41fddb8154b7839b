"""Load downloaded pickles (Yoon's TED dataset, the TED Gesture-Type release) without running their code.

A pickle may name any importable callable and have it called on load (`__reduce__`), so a crafted file can
run `os.system`. This unpickler resolves only the few globals needed to rebuild plain containers, numbers,
strings and numpy arrays; any other global is refused before anything is called.
"""

from __future__ import annotations

import io
import pickle
from pathlib import Path

from tgt_dataset.errors import InputError

# (module, name) pairs a pickle of plain data with numpy arrays needs. numpy moved its internals from
# numpy.core to numpy._core in 2.0; files written by either version name one or the other. `_codecs.encode`
# only turns a str into bytes: protocol 2 pickles use it for every bytes object.
_ALLOWED = {
    ("builtins", n) for n in ("dict", "list", "tuple", "set", "frozenset", "str", "bytes", "bytearray", "int",
                              "float", "complex", "bool")
} | {
    ("collections", "OrderedDict"),
    ("_codecs", "encode"),
    ("numpy", "ndarray"),
    ("numpy", "dtype"),
} | {(f"numpy.{core}.{mod}", name) for core in ("core", "_core")
     for mod, name in (("multiarray", "_reconstruct"), ("multiarray", "scalar"), ("numeric", "_frombuffer"))}


class RefusedGlobal(pickle.UnpicklingError):
    pass


class _RestrictedUnpickler(pickle.Unpickler):
    def find_class(self, module: str, name: str):
        if (module, name) not in _ALLOWED:
            raise RefusedGlobal(f"refused to load global {module}.{name} (only plain containers, numbers, "
                                "strings and numpy arrays are allowed)")
        return super().find_class(module, name)


def safe_loads(data: bytes, *, path="<bytes>"):
    """Unpickle `data`, admitting only plain containers, numbers, strings and numpy arrays."""
    try:
        # encoding="latin1" lets numpy arrays pickled under Python 2 load; Python 3 pickles are unaffected.
        return _RestrictedUnpickler(io.BytesIO(data), encoding="latin1").load()
    except RefusedGlobal as e:
        raise InputError(path, f"unsafe pickle: {e}; the file was not loaded") from None
    except (pickle.UnpicklingError, EOFError, ValueError, TypeError, AttributeError, IndexError,
            ImportError, MemoryError) as e:
        raise InputError(path, f"not a readable pickle ({type(e).__name__}: {e})") from None


def safe_load(path):
    """Read and unpickle a file with `safe_loads`; errors name the file."""
    p = Path(path)
    try:
        data = p.read_bytes()
    except FileNotFoundError:
        raise InputError(p, "file is missing") from None
    except IsADirectoryError:
        raise InputError(p, "expected a pickle file, got a folder") from None
    return safe_loads(data, path=p)
