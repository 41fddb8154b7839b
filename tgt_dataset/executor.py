"""Map a pure per-video function over work items: serially, or in a local process pool.

Stages call `map_videos` and never touch the pool themselves, so a distributed engine (Ray, Dask, Spark) can
replace this module without changing a stage: it only has to keep the contract below.

Contract: `fn` and every item are picklable; `fn(item)` has no side effects beyond files it writes under paths
named by the item; results come back in the order of `items`, whatever the number of workers, so a stage's
output does not depend on scheduling.
"""

from __future__ import annotations

import logging
from collections.abc import Callable, Iterable, Iterator
from concurrent.futures import ProcessPoolExecutor

from tqdm import tqdm

log = logging.getLogger(__name__)


def iter_videos(fn: Callable, items: Iterable, workers: int = 1, desc: str = "videos") -> Iterator:
    """Yield fn(item) for each item, in order, as results become available (progress on stderr).

    workers <= 1 runs in this process (easiest to debug, no pickling); more starts a process pool.
    An exception raised by fn propagates at the item it belongs to; pending items are cancelled."""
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
        with ProcessPoolExecutor(max_workers=n) as pool:
            futures = [pool.submit(fn, item) for item in items]
            try:
                for fut in futures:
                    yield fut.result()
                    bar.update()
            finally:
                for fut in futures:
                    fut.cancel()
    finally:
        bar.close()


def map_videos(fn: Callable, items: Iterable, workers: int = 1, desc: str = "videos") -> list:
    """[fn(item) for item in items], ordered and deterministic, over `workers` processes."""
    return list(iter_videos(fn, items, workers, desc))
