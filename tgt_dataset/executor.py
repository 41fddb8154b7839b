"""Map a pure per-video function over work items: serially, or in a local process pool.

Stages call `map_videos` and never touch the pool themselves, so a distributed engine (Ray, Dask, Spark) can
replace this module without changing a stage: it only has to keep the contract below.

Contract: `fn` and every item are picklable; `fn(item)` has no side effects beyond files it writes under paths
named by the item; results come back in the order of `items`, whatever the number of workers, so a stage's
output does not depend on scheduling.

Interrupts: workers ignore SIGINT (a Ctrl-C reaches the whole process group, and only the main process should
act on it). When the consumer stops for any reason (an item's error, Ctrl-C, SIGTERM turned into
KeyboardInterrupt by the CLI) the pool's processes are terminated and joined before the exception travels on,
so no worker is left running and none writes into a temporary folder the stage is about to remove.
"""

from __future__ import annotations

import logging
import multiprocessing
import signal
from collections.abc import Callable, Iterable, Iterator
from concurrent.futures import ProcessPoolExecutor

from tqdm import tqdm

from .interrupts import signals_deferred

log = logging.getLogger(__name__)

_JOIN_TIMEOUT_S = 3.0


def _worker_init() -> None:
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    # a forked worker inherits the CLI's SIGTERM handler; terminate() must end it, not raise inside it
    signal.signal(signal.SIGTERM, signal.SIG_DFL)


def _stop_pool(pool: ProcessPoolExecutor) -> None:
    """Cancel what has not started, end the processes that run, and wait (briefly) until they are gone."""
    # ProcessPoolExecutor has no public way to stop running calls; its process table is stable in CPython
    procs = list((getattr(pool, "_processes", None) or {}).values())
    pool.shutdown(wait=False, cancel_futures=True)
    for p in procs:
        if p.is_alive():
            p.terminate()
    for p in procs:
        p.join(_JOIN_TIMEOUT_S)
        if p.is_alive():
            p.kill()
            p.join(_JOIN_TIMEOUT_S)


def iter_videos(fn: Callable, items: Iterable, workers: int = 1, desc: str = "videos",
                mp_context: str | None = None) -> Iterator:
    """Yield fn(item) for each item, in order, as results become available (progress on stderr).

    workers <= 1 runs in this process (easiest to debug, no pickling); more starts a process pool
    (`mp_context` "spawn" for work that must not fork, e.g. a process-global C engine).
    An exception raised by fn propagates at the item it belongs to; pending and running items are stopped."""
    items = list(items)
    bar = tqdm(total=len(items), desc=desc, unit="video", leave=False, disable=len(items) < 2)
    try:
        if workers <= 1 or len(items) < 2:
            for item in items:
                yield fn(item)
                bar.update()
            return
        n = min(int(workers), len(items))
        log.debug("mapping %d items over %d processes", len(items), n)
        ctx = multiprocessing.get_context(mp_context) if mp_context else None
        pool = ProcessPoolExecutor(max_workers=n, mp_context=ctx, initializer=_worker_init)
        try:
            futures = [pool.submit(fn, item) for item in items]
            for fut in futures:
                yield fut.result()
                bar.update()
        except BaseException:  # an item's error, Ctrl-C, SIGTERM, or the consumer closing the generator
            with signals_deferred():
                _stop_pool(pool)
            raise
        pool.shutdown(wait=True)
    finally:
        bar.close()


def map_videos(fn: Callable, items: Iterable, workers: int = 1, desc: str = "videos",
               mp_context: str | None = None) -> list:
    """[fn(item) for item in items], ordered and deterministic, over `workers` processes."""
    return list(iter_videos(fn, items, workers, desc, mp_context))
