"""On the embedded synthetic corpus (`tgt synth`), whose concepts, types and motion are known."""

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from library_build.library import end_labans, load_libraries

ROOT = Path(__file__).resolve().parents[2]
TGT = Path(sys.executable).with_name("tgt")
pytestmark = pytest.mark.slow


@pytest.fixture(scope="module")
def synth_libs(tmp_path_factory):
    if not (ROOT / "tgt_dataset" / "synth" / "stage.py").is_file() or not (ROOT / "configs" / "synth.yaml").is_file():
        pytest.skip("tgt synth is not in this checkout")
    tmp = tmp_path_factory.mktemp("synth")
    r = subprocess.run([str(TGT), "synth", f"out={tmp / 'synth'}", "talks=6", "seed=0"], capture_output=True,
                       text=True, timeout=600, cwd=tmp)
    assert r.returncode == 0, r.stderr
    r = subprocess.run([str(TGT), "build-libraries", f"corpus={tmp / 'synth'}", f"out={tmp / 'libs'}",
                        "encoder=tiny", "progress=false", "split=all"], capture_output=True, text=True, timeout=600,
                       cwd=tmp)  # every split: these libraries are probed, not evaluated against held-out clips
    assert r.returncode == 0, r.stderr
    return tmp / "libs", r.stdout.strip().splitlines()[-1]


def test_summary_and_purity(synth_libs):
    _, line = synth_libs
    parts = line.split(", ")
    assert parts[0].startswith("imagistic ") and " clusters" in parts[0]
    assert parts[1].startswith("beat ") and parts[2].startswith("no-gesture ") and parts[3].startswith("purity ")
    assert float(parts[3].split()[1]) > 0.3  # concepts that look alike cap it (decisions/imagistic-clusters.md)


def test_beat_warps_land_every_keyframe(synth_libs):
    libs = load_libraries(synth_libs[0])
    rng = np.random.default_rng(0)
    for _ in range(50):
        n = int(rng.integers(20, 150))
        akf = np.sort(rng.choice(np.arange(n), int(rng.integers(1, 6)), replace=False))
        r = libs.beat.query(akf, n)
        assert r.n_frames == n
        assert np.array_equal(r.motion[r.keyframes], libs.beat.motion(r.entry)[r.detail["source_keyframes"]])
        if r.detail["exact_count"]:
            assert np.array_equal(r.keyframes, akf)


def test_no_gesture_ends_match_their_neighbours(synth_libs):
    libs = load_libraries(synth_libs[0])
    same = total = 0
    for i in range(len(libs.beat)):
        prev = end_labans(libs.beat.motion(i))[1]
        nxt = end_labans(libs.beat.motion((i + 1) % len(libs.beat)))[0]
        r = libs.no_gesture.query(prev, nxt, 40)
        first, last = end_labans(r.motion)
        total += 1
        same += np.array_equal(first[[1, 3]], prev[[1, 3]]) and np.array_equal(last[[1, 3]], nxt[[1, 3]])
    assert same / total > 0.5


def test_concept_words_retrieve_their_concept(synth_libs):
    libs = load_libraries(synth_libs[0])
    lib = libs.imagistic
    concept = lib.entries["concept"].to_numpy()
    hits = 0
    for row in range(len(lib.words)):
        sentence = lib.words["sentence"].iloc[row].split()
        r = lib.query([int(lib.words["position"].iloc[row])], sentence, rng=row)[0]
        hits += concept[r.entry] == concept[lib.word_entry[row]]
    assert hits / len(lib.words) > 0.9
