import os
import pickle

import numpy as np
import pytest

from tgt_dataset.errors import InputError
from tgt_dataset.ingest.safe_pickle import safe_load, safe_loads


class _RunsCode:
    def __init__(self, marker):
        self.marker = marker

    def __reduce__(self):
        return (os.system, (f"touch {self.marker}",))


class _Custom:
    pass


@pytest.mark.parametrize("protocol", [0, 2, 4, 5])
def test_plain_data_and_numpy_load(protocol):
    data = {"vid": "abc", "clips": [{"skeletons": np.arange(24, dtype=np.float32).reshape(1, 24), "n": 3,
                                     "f": np.float64(2.5), "words": [["hi", 1, 2]], "t": (1, None, True)}],
            "obj": np.array([1, "a"], dtype=object)}
    back = safe_loads(pickle.dumps(data, protocol=protocol))
    np.testing.assert_array_equal(back["clips"][0]["skeletons"], data["clips"][0]["skeletons"])
    assert back["clips"][0]["words"] == [["hi", 1, 2]] and back["clips"][0]["f"] == 2.5
    assert back["clips"][0]["t"] == (1, None, True) and list(back["obj"]) == [1, "a"]


def test_crafted_pickle_is_refused_and_does_not_run(tmp_path):
    marker = tmp_path / "pwned"
    f = tmp_path / "evil.pickle"
    f.write_bytes(pickle.dumps([{"clips": [_RunsCode(marker)]}]))
    with pytest.raises(InputError) as e:
        safe_load(f)
    assert "evil.pickle" in str(e.value) and "refused" in str(e.value) and "system" in str(e.value)
    assert not marker.exists()


def test_custom_class_is_refused(tmp_path):
    with pytest.raises(InputError, match="refused to load global"):
        safe_loads(pickle.dumps(_Custom()))


def test_truncated_pickle_names_the_file(tmp_path):
    f = tmp_path / "cut.pickle"
    f.write_bytes(pickle.dumps({"a": list(range(100))})[:20])
    with pytest.raises(InputError, match="cut.pickle: not a readable pickle"):
        safe_load(f)
