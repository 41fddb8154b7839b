import pytest

from tgt_dataset.executor import iter_videos, map_videos


def _square(x):
    return x * x


def _fail_on_three(x):
    if x == 3:
        raise ValueError("three")
    return x


@pytest.mark.parametrize("workers", [1, 2])
def test_map_videos_is_ordered(workers):
    assert map_videos(_square, range(7), workers=workers) == [0, 1, 4, 9, 16, 25, 36]


@pytest.mark.parametrize("workers", [1, 2])
def test_errors_surface_at_their_item(workers):
    seen = []
    with pytest.raises(ValueError, match="three"):
        for r in iter_videos(_fail_on_three, range(6), workers=workers):
            seen.append(r)
    assert seen == [0, 1, 2]


def test_empty():
    assert map_videos(_square, [], workers=2) == []


@pytest.mark.parametrize("workers", [1, 2])
def test_progress_counting_does_not_change_results(workers):
    # count feeds the frames/s of the progress bar; a count that fails must not fail the run
    assert map_videos(_square, range(5), workers=workers, count=lambda r: r) == [0, 1, 4, 9, 16]
    assert map_videos(_square, range(3), workers=workers, count=lambda r: 1 / 0) == [0, 1, 4]


def test_executor_options_are_checked():
    from tgt_dataset.errors import TgtError

    with pytest.raises(TgtError, match="expected one of local, ray"):
        map_videos(_square, range(3), executor="spark")
    with pytest.raises(TgtError, match="ray_address"):
        map_videos(_square, range(3), ray_address="10.0.0.1:6379")


def test_ray_is_not_imported_by_the_local_executor():
    import subprocess
    import sys

    code = ("import sys; from tgt_dataset.executor import map_videos; "
            "map_videos(abs, [-1, 2], workers=1); print('ray' in sys.modules)")
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert r.stdout.strip() == "False", r.stderr[-500:]



def _half_a_result_then_hang(x):
    """Item 0 plays a worker stopped mid-write: it writes the header of a 1000-byte result and a few of its
    bytes into the pool's result pipe, then hangs; the other item just waits."""
    import gc
    import multiprocessing.queues
    import os
    import struct
    import time

    if x == 0:
        queue = next(o for o in gc.get_objects() if isinstance(o, multiprocessing.queues.SimpleQueue))
        os.write(queue._writer.fileno(), struct.pack("!i", 1000) + b"partial")
    time.sleep(600)


def test_a_worker_stopped_mid_result_does_not_leave_the_pool_thread_waiting():
    """The interpreter's exit joins the pool's manager thread; one left in recv() on half a message hangs the
    command for ever after Ctrl-C or `kill PID` (seen in CI). Stopping the pool must end that thread too."""
    import multiprocessing
    import time
    from concurrent.futures import ProcessPoolExecutor

    from tgt_dataset.executor import _stop_pool, _worker_init

    pool = ProcessPoolExecutor(2, mp_context=multiprocessing.get_context("fork"), initializer=_worker_init)
    futures = [pool.submit(_half_a_result_then_hang, i) for i in range(2)]
    manager, writer = pool._executor_manager_thread, pool._result_queue._writer
    time.sleep(1.5)  # the manager thread has read the header and waits for the rest
    assert not any(f.done() for f in futures)
    try:
        _stop_pool(pool)
        manager.join(10)
        assert not manager.is_alive(), "the pool's manager thread still waits on the half-written result"
    finally:
        if manager.is_alive():  # let this test process exit even when the assertion failed
            writer.close()
