"""The libraries keep their corpus's motion statistics (manifest `motion_stats`), and a generated motion is
compared with them (library_build/motion_stats.py; `tgt generate` prints the line and writes motion_stats.json)."""

import numpy as np
import pytest

from library_build.library import read_manifest
from library_build.motion_stats import compare, corpus_motion_stats, line
from tgt_dataset.corpus import read_corpus


def test_the_manifest_keeps_the_corpus_motion_statistics(built, corpus_dir):
    out, _ = built
    st = read_manifest(out)["motion_stats"]
    assert st["clips"] > 0 and st["acceleration"] > 0 and st["jerk"] > 0
    assert abs(sum(st["speed_histogram"]) - 1) < 1e-9 and len(st["speed_bins"]) == len(st["speed_histogram"]) + 1
    # the corpus's own motion compares as about itself; a still body and a shaking one do not
    c = read_corpus(corpus_dir)
    seg = next(s for s in c.segments() if c.has_poses(s.id) and "3d" in c.streams(s.id))
    m = np.asarray(c.pose(seg.id, "3d").positions, np.float64)
    own = compare(m, 25.0, st)
    assert 0.3 < own["acceleration_ratio"] < 3 and own["speed_hellinger"] < 0.5
    shaky = compare(m + np.random.default_rng(0).normal(0, 0.02, m.shape), 25.0, st)
    assert shaky["jerk_ratio"] > 5 * own["jerk_ratio"] and shaky["speed_hellinger"] > own["speed_hellinger"]
    still = compare(np.repeat(m[:1], len(m), axis=0), 25.0, st)
    assert still["acceleration"] == 0 and still["speed_hellinger"] > own["speed_hellinger"]
    assert line(own).startswith("motion against the libraries' corpus (")


def test_another_rate_is_compared_at_the_corpus_rate():
    rng = np.random.default_rng(1)
    t = np.arange(200) / 25.0
    m = 0.1 * np.sin(2 * np.pi * t)[:, None, None] + rng.normal(0, 0.001, (200, 13, 3))
    st = corpus_motion_stats([m], 25.0)
    from tgt_dataset.timeseries import resample_rate

    fast = resample_rate(m, 25.0, 50.0)
    assert compare(fast, 50.0, st)["acceleration_ratio"] == pytest.approx(1.0, rel=0.15)
