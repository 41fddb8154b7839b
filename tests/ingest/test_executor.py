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
