"""Signals: SIGTERM handled like Ctrl-C, and clean-up that a second signal cannot cut short.

The CLI turns SIGTERM into `Terminated` (a KeyboardInterrupt), so every `finally` / `except BaseException` that
removes a temporary folder or stops a worker pool runs for both signals, and the process exits within seconds."""

from __future__ import annotations

import signal
import threading
from contextlib import contextmanager


class Terminated(KeyboardInterrupt):
    """SIGTERM, delivered as an exception so that clean-up code runs."""


def _raise_terminated(signum, frame):
    raise Terminated(f"signal {signum}")


def handle_sigterm() -> None:
    """Make SIGTERM raise `Terminated` in the main thread (call once, from the CLI's main)."""
    if threading.current_thread() is threading.main_thread():
        signal.signal(signal.SIGTERM, _raise_terminated)


def ignore_signals() -> None:
    """From here on SIGINT and SIGTERM are ignored (the CLI calls it once its clean-up is done and it exits)."""
    if threading.current_thread() is threading.main_thread():
        for sig in (signal.SIGINT, signal.SIGTERM):
            signal.signal(sig, signal.SIG_IGN)


@contextmanager
def signals_deferred():
    """Hold SIGINT and SIGTERM until the block ends, then act on the first that came (main thread only).

    Python runs signal handlers in the main thread whatever thread the kernel delivered to, so blocking the
    signal mask of one thread is not enough: the handlers themselves are swapped for a recorder. A second
    Ctrl-C during clean-up would otherwise land anywhere, e.g. between a child's reaping and the bookkeeping
    of it, and leave the pool's manager thread waiting forever on a child that is already gone."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    caught: list[int] = []
    old = {sig: signal.signal(sig, lambda signum, frame: caught.append(signum))
           for sig in (signal.SIGINT, signal.SIGTERM)}
    try:
        yield
    finally:
        for sig, handler in old.items():
            signal.signal(sig, handler)
    if caught:
        handler = old[caught[0]]
        if callable(handler):
            handler(caught[0], None)
        elif handler == signal.SIG_DFL:
            signal.raise_signal(caught[0])
