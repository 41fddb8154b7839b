"""executor=ray on a real local Ray cluster (one per module, 2 CPUs): ordered results, the item's own errors,
dead workers retried or reported, ingest and synth byte-identical to the local pool, resumable after a stop,
and the CLI joining the cluster with ray_address=."""

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from tgt_dataset.errors import TgtError
from tgt_dataset.executor import iter_videos, map_videos
from tgt_dataset.ingest.common import IngestParams
from tgt_dataset.ingest.stage import ingest, shard_cache_dir
from tgt_dataset.provenance import sha256_input

from .conftest import body25_person

ray = pytest.importorskip("ray")
REPO = Path(__file__).resolve().parents[2]


@pytest.fixture(scope="module")
def cluster():
    """A local Ray instance shared by the module; the executor joins it (and leaves it running)."""
    if ray.is_initialized():
        ray.shutdown()
    ctx = ray.init(num_cpus=2, num_gpus=0, include_dashboard=False, object_store_memory=96 * 1024 * 1024,
                   logging_level="WARNING", runtime_env={"env_vars": {"PYTHONPATH": os.pathsep.join([str(REPO), str(REPO / "tests")])}})
    yield ctx.address_info["gcs_address"]
    ray.shutdown()


def _square(x):
    return x * x


def _fail_on_three(x):
    if x == 3:
        raise ValueError("three")
    return x


def _die_once(item):
    """Kills its own worker process the first time it sees an item (a marker file says it has)."""
    x, marker = item
    if not os.path.exists(marker):
        Path(marker).write_text("died")
        os._exit(1)
    return x * 10


def _always_die(item):
    os._exit(1)


class _Named:
    def __init__(self, label):
        self.label = label


def test_ordered_results(cluster):
    assert map_videos(_square, range(9), workers=2, executor="ray") == [x * x for x in range(9)]
    assert map_videos(_square, [], workers=2, executor="ray") == []


def test_an_items_error_surfaces_at_its_item_with_its_own_type(cluster):
    seen = []
    with pytest.raises(ValueError, match="three"):
        for r in iter_videos(_fail_on_three, range(6), workers=2, executor="ray"):
            seen.append(r)
    assert seen == [0, 1, 2]


def test_a_worker_that_dies_is_retried_then_reported(cluster, tmp_path):
    marker = tmp_path / "m"
    assert map_videos(_die_once, [(4, str(marker))], executor="ray", retries=1) == [40]
    assert marker.read_text() == "died"  # it did die once, and the retry gave the result
    out = map_videos(_always_die, [_Named("talk_a")], executor="ray", retries=0,
                     crashed=lambda item, msg: f"{item.label}: {msg}")
    assert out[0].startswith("talk_a: its Ray worker died 1 time(s)")
    with pytest.raises(TgtError, match="talk_a: its Ray worker died"):
        map_videos(_always_die, [_Named("talk_a")], executor="ray", retries=0)


def test_unknown_executor_is_a_one_line_error():
    with pytest.raises(TgtError, match="executor='dask'"):
        map_videos(_square, [1], executor="dask")
    with pytest.raises(TgtError, match="needs executor=ray"):
        map_videos(_square, [1], ray_address="127.0.0.1:1")


# --- ingest ---------------------------------------------------------------------------------------------------

def _openpose(root: Path, videos=4, frames=60):
    rng = np.random.default_rng(7)
    for v in range(videos):
        d = root / f"talk{v}"
        d.mkdir(parents=True)
        for t in range(frames):
            people = []
            for k, cx in enumerate((640.0, 250.0)):
                p = body25_person(rng, center=(cx + 30 * np.sin(t / 5 + v), 360), scale=1.0 if k == 0 else 0.5)
                people.append({"person_id": [-1], "pose_keypoints_2d": p.ravel().round(3).tolist(),
                               "face_keypoints_2d": rng.uniform(500, 700, 210).round(3).tolist(),
                               "hand_left_keypoints_2d": rng.uniform(500, 700, 63).round(3).tolist(),
                               "hand_right_keypoints_2d": rng.uniform(500, 700, 63).round(3).tolist()})
            (d / f"talk{v}_{t:012d}_keypoints.json").write_text(json.dumps({"version": 1.3, "people": people}))
    (root / "README.txt").write_text("not a frame: hashed by the driver")
    return root


def _files(out: Path) -> dict:
    return json.loads((out / "_stage.json").read_text())["files"]


def _stage(out: Path) -> dict:
    """All of _stage.json but the git commit (others commit to this checkout while tests run)."""
    d = json.loads((out / "_stage.json").read_text())
    d.pop("git_commit")
    return d


@pytest.fixture(scope="module")
def corpus(tmp_path_factory):
    root = _openpose(tmp_path_factory.mktemp("op") / "openpose")
    ref = root.parent / "local1"
    ingest("openpose", root, ref, IngestParams("openpose", clip_seconds=1.0), workers=1)
    return root, ref


def test_ingest_is_byte_identical_whatever_the_executor(cluster, corpus, tmp_path):
    root, ref = corpus
    params = IngestParams("openpose", clip_seconds=1.0)
    ingest("openpose", root, tmp_path / "ray", params, workers=2, executor="ray")
    ingest("openpose", root, tmp_path / "ray_resume_off", params, workers=2, executor="ray", resume=False)
    files = _files(ref)
    assert len([f for f in files if f.startswith("poses/")]) == 12  # 4 videos x 3 clips of 1 s (2.4 s each)
    for name in ("ray", "ray_resume_off"):
        assert _files(tmp_path / name) == files, name
        # the rest of _stage.json too: the executor options are not part of the recorded config
        assert _stage(tmp_path / name) == _stage(ref), name
    # the input hash made from the workers' hashes is provenance's own digest of the folder
    stage = json.loads((ref / "_stage.json").read_text())
    assert stage["inputs"]["input"]["sha256"] == sha256_input(root)
    assert not list(tmp_path.glob(".*partial*")), "the shard cache is removed once the artifact is in place"


def test_rerun_after_a_stop_redoes_only_the_missing_videos(cluster, corpus, tmp_path):
    src, ref = corpus
    root = tmp_path / "openpose"
    subprocess.run(["cp", "-a", str(src), str(root)], check=True)
    params = IngestParams("openpose", clip_seconds=1.0)
    bad = root / "talk2" / "talk2_000000000005_keypoints.json"
    good = bad.read_bytes()
    bad.write_text("{broken")
    out = tmp_path / "corpus"
    with pytest.raises(TgtError, match="talk2_000000000005"):
        ingest("openpose", root, out, params, workers=2, executor="ray")
    assert not out.exists()
    cache = shard_cache_dir(out, "openpose", root, params)
    entries = sorted(p.name for p in cache.iterdir() if not p.name.startswith("."))
    assert any(e.startswith("talk0-") for e in entries) and not any(e.startswith("talk2-") for e in entries)
    # poison a finished video in a way only a re-read would notice (same sizes and times): a rerun that
    # redid it would fail on it; one that reuses its shard gives the reference bytes
    frame = root / "talk0" / "talk0_000000000000_keypoints.json"
    st = frame.stat()
    frame.write_bytes(b"[" + b" " * (st.st_size - 2) + b"]")
    os.utime(frame, ns=(st.st_atime_ns, st.st_mtime_ns))
    os.utime(frame.parent, ns=(frame.parent.stat().st_atime_ns, frame.parent.stat().st_mtime_ns))
    bad.write_bytes(good)
    ingest("openpose", root, out, params, workers=2, executor="ray")
    # the same bytes as a fresh run (the report names the other input folder: aside)
    assert {k: v for k, v in _files(out).items() if not k.startswith("report.")} == \
        {k: v for k, v in _files(ref).items() if not k.startswith("report.")}
    assert not cache.exists()


def test_local_pool_resume_on_request(corpus, tmp_path):
    root, ref = corpus
    ingest("openpose", root, tmp_path / "c", IngestParams("openpose", clip_seconds=1.0), workers=1, resume=True)
    assert _files(tmp_path / "c") == _files(ref)
    with pytest.raises(TgtError, match="resume="):
        ingest("openpose", root, tmp_path / "d", IngestParams("openpose"), resume="sometimes")


def test_cli_joins_the_cluster_with_ray_address(cluster, corpus, tmp_path):
    root, ref = corpus
    out = tmp_path / "cli"
    r = subprocess.run([sys.executable, "-m", "tgt_dataset.cli", "ingest", "source=openpose", f"input={root}",
                        f"out={out}", "clip_seconds=1.0", "executor=ray", f"ray_address={cluster}", "workers=2",
                        f"work={tmp_path}/w"], capture_output=True, text=True, timeout=120, cwd=tmp_path)
    assert r.returncode == 0, r.stderr[-1500:]
    assert "ingested 12 segments" in r.stdout
    assert _files(out) == _files(ref)


def test_synth_is_byte_identical_on_ray(cluster, tmp_path):
    from tgt_dataset.synth.stage import make_synth_corpus

    kw = dict(talks=2, seed=4, clips_per_talk=1, progress=False)
    make_synth_corpus(tmp_path / "local", workers=1, **kw)
    make_synth_corpus(tmp_path / "ray", workers=2, executor="ray", **kw)
    assert _stage(tmp_path / "ray") == _stage(tmp_path / "local")
    assert _files(tmp_path / "ray" / "corpus") == _files(tmp_path / "local" / "corpus")
