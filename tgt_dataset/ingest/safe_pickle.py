"""Load downloaded pickles (Yoon's TED dataset, the TED Gesture-Type release) without running their code.

A pickle may name any importable callable and have it called on load (`__reduce__`), so a crafted file can
run `os.system`. This unpickler resolves only the few globals needed to rebuild plain containers, numbers,
strings and numpy arrays; any other global is refused before anything is called.
"""

from __future__ import annotations

import io
import pickle
import pickletools
from pathlib import Path

from tgt_dataset.errors import InputError
from tgt_dataset.input_guard import check_size, excerpt, read_head, short

# A pickle starts with an opcode: PROTO (0x80) for protocol 2 and later, any opcode for protocols 0 and 1.
_FIRST_OPCODES = {op.code.encode("latin-1") for op in pickletools.opcodes}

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


def _unpickle(f, path):
    try:
        # encoding="latin1" lets numpy arrays pickled under Python 2 load; Python 3 pickles are unaffected.
        return _RestrictedUnpickler(f, encoding="latin1").load()
    except RefusedGlobal as e:
        raise InputError(path, f"unsafe pickle: {short(e)}; the file was not loaded") from None
    except (pickle.UnpicklingError, EOFError, ValueError, TypeError, AttributeError, IndexError,
            ImportError, MemoryError, OverflowError, KeyError, RecursionError) as e:
        raise InputError(path, f"not a readable pickle ({type(e).__name__}: {short(e)})") from None


def safe_loads(data: bytes, *, path="<bytes>"):
    """Unpickle `data`, admitting only plain containers, numbers, strings and numpy arrays."""
    return _unpickle(io.BytesIO(data), path)


def safe_load(path):
    """Unpickle a file with the restrictions of `safe_loads`, streamed from disk (memory follows the objects,
    not the file); errors name the file. Refused before unpickling: a file over the size cap
    (input_guard.CAPS), and one whose first byte is no pickle opcode (NUL bytes, text, an npz...)."""
    p = Path(path)
    check_size(p, "pickle")
    head = read_head(p, 16)
    if not head:
        raise InputError(p, "empty file; expected a pickle")
    if head[:1] not in _FIRST_OPCODES:
        raise InputError(p, f"not a pickle (it starts {excerpt(head)})")
    with open(p, "rb") as f:
        return _unpickle(f, p)
