import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from library_build.qa import beat_layout, imagistic_layout, laban_label, no_gesture_layout, record_libraries
from tgt_dataset.motion.laban import state_code

TGT = Path(sys.executable).with_name("tgt")


def test_labels_and_layouts(libs):
    codes = [state_code("Forward", "Normal"), state_code("Forward", "Normal"), 0, state_code("Place", "Low")]
    assert laban_label(codes) == "R:FN L:PL"
    img = imagistic_layout(libs.imagistic, max_clusters=4, per_cluster=2)
    assert len({it["col"] for it in img}) == 4 and max(it["row"] for it in img) <= 1
    for it in img:  # every shown member belongs to its column's cluster; the medoid heads the column
        c = libs.imagistic.entries["cluster"].iloc[it["entry"]]
        assert all(libs.imagistic.entries["cluster"].iloc[o["entry"]] == c for o in img if o["col"] == it["col"])
    heads = [it for it in img if it["row"] == 0]
    assert all(it["label"].startswith("cluster ") for it in heads)
    beats = beat_layout(libs.beat, 6)
    counts = [int(libs.beat.counts[it["entry"]]) for it in beats]
    assert len(set(counts)) == min(6, len(libs.beat.available))  # spread over keyframe counts
    ng = no_gesture_layout(libs.no_gesture, 5)
    assert len(ng) == 5 and all("\n> " in it["label"] for it in ng)


def test_recording_is_written(built, libs, tmp_path):
    out = tmp_path / "lib.rrd"
    shown = record_libraries(libs, out, clusters=3, per_cluster=2, beats=4, no_gestures=4)
    assert shown == {"imagistic": 6, "beat": 4, "no_gesture": 4}
    assert out.stat().st_size > 10_000


def test_command(built, tmp_path):
    out = tmp_path / "q.rrd"
    r = subprocess.run([str(TGT), "qa", "library", f"library={built[0]}", f"out={out}", "which=beat",
                        "beats=3"], capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr
    assert r.stdout.strip().splitlines()[-1] == f"wrote {out}: 3 beat"
    again = subprocess.run([str(TGT), "qa", "library", f"library={built[0]}", f"out={out}"], capture_output=True,
                           text=True, timeout=120)
    assert again.returncode == 1 and "already exists" in again.stderr


@pytest.mark.slow
def test_headless_screenshot(libs, tmp_path):
    from library_build.qa import screenshot
    if not (shutil.which("rerun") or Path(sys.executable).with_name("rerun").exists()):
        pytest.skip("no rerun viewer executable")
    out = tmp_path / "lib.rrd"
    record_libraries(libs, out, clusters=3, per_cluster=2, beats=4, no_gestures=4)
    png = tmp_path / "lib.png"
    if not screenshot(out, png, "800x600"):
        pytest.skip("the rerun viewer cannot render here (no Vulkan/GL driver)")
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
