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
