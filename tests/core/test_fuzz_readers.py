"""Every reader against hostile files (issue 14 item 5; docs/reliability.md).

For each reader (OpenPose JSON file and folder, Gentle JSON, TextGrid, MTurk CSV, Kinect CSV, BVH, Human3.6M npz,
TED Gesture-Type and Yoon pickles, the corpus artifact's tables, stage file and pose shards) and each kind of bad
input (empty, truncated, NUL bytes, random bytes, NaN, a huge token, wrong layout, oversized) the reader must
stop with a clear one-line error: an InputError (a TgtError) whose message names the file, is short, holds no
control character, and leaves nothing behind. Oversized inputs are sparse files (truncate(): no disk used);
their peak memory, and that of a 64 MB NUL file, is measured in a subprocess. A few cases go through the `tgt`
command line to check the user sees one line and no traceback, and that no artifact or temporary folder is left.
"""

from __future__ import annotations

import io
import json
import os
import pickle
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from tgt_dataset.errors import TgtError

ROOT = Path(__file__).resolve().parents[2]
TGT = ROOT / ".venv" / "bin" / "tgt"
MB = 1 << 20
MAX_MESSAGE = 320  # characters a message may add to the path it names


# -- valid samples (the truncated case cuts them in half) -------------------------------------------------
_BODY25 = {  # a frontal person (px offsets; image y down, the speaker's right shoulder on the image left)
    "Nose": (0, -120), "Neck": (0, -60), "RShoulder": (-80, -55), "RElbow": (-110, 30), "RWrist": (-100, 110),
    "LShoulder": (80, -55), "LElbow": (110, 30), "LWrist": (100, 110), "MidHip": (0, 150), "RHip": (-40, 150),
    "RKnee": (-45, 300), "RAnkle": (-45, 440), "LHip": (40, 150), "LKnee": (45, 300), "LAnkle": (45, 440),
    "REye": (-15, -135), "LEye": (15, -135), "REar": (-35, -125), "LEar": (35, -125), "LBigToe": (55, 460),
    "LSmallToe": (65, 455), "LHeel": (40, 450), "RBigToe": (-55, 460), "RSmallToe": (-65, 455), "RHeel": (-40, 450)}


def _openpose() -> bytes:
    from tgt_dataset.skeletons import get_skeleton

    names = get_skeleton("openpose_body25").joint_names
    xs = [v for n in names for v in (640.0 + _BODY25[n][0], 360.0 + _BODY25[n][1], 0.9)]
    return json.dumps({"version": 1.3, "people": [{"person_id": [-1], "pose_keypoints_2d": xs}]}).encode()


GENTLE = json.dumps({"transcript": "so we built a wall", "words": [
    {"word": w, "alignedWord": w, "case": "success", "start": 0.5 * i, "end": 0.5 * i + 0.4}
    for i, w in enumerate("so we built a wall".split())]}).encode()
TEXTGRID = b'''File type = "ooTextFile"
Object class = "TextGrid"

xmin = 0
xmax = 2
tiers? <exists>
size = 1
item []:
    item [1]:
        class = "IntervalTier"
        name = "words"
        xmin = 0
        xmax = 2
        intervals: size = 2
        intervals [1]:
            xmin = 0
            xmax = 1
            text = "hello"
        intervals [2]:
            xmin = 1
            xmax = 2
            text = "world"
'''
MTURK_HEAD = ("HITId,AssignmentId,WorkerId,AssignmentStatus,WorkTimeInSeconds,LifetimeApprovalRate,"
              "Input.clip_id,Answer.annotation\n")
MTURK = (MTURK_HEAD + 'H1,A1,W1,Submitted,30,100% (200/200),c1,"[{""start"": 0.1, ""end"": 0.9}]"\n').encode()


def _kinect_row(ts: int, value: str = "0.5") -> str:
    return f"{ts}," + ",".join(f"{value},{value},{value},2" for _ in range(25)) + ",\n"


KINECT = _kinect_row(130_000_000_000).encode()  # one row: cut in half it is a short row, an error
BVH = b"""HIERARCHY
ROOT Hips
{
  OFFSET 0 0 0
  CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation
  JOINT Chest
  {
    OFFSET 0 10 0
    CHANNELS 3 Zrotation Xrotation Yrotation
    End Site
    {
      OFFSET 0 10 0
    }
  }
}
MOTION
Frames: 2
Frame Time: 0.033333
0 90 0 0 0 0 0 0 0
0 90 0 0 0 0 0 0 0
"""


def _npz(**arrays) -> bytes:
    buf = io.BytesIO()
    np.savez(buf, **arrays)
    return buf.getvalue()


def _h36m(s=None) -> bytes:
    names = np.array([f"S1_Directions_1.54138969_{i:06d}.jpg" for i in (1, 2, 3)])
    s = np.concatenate([np.random.default_rng(0).normal(0, 0.3, (3, 17, 3)), np.ones((3, 17, 1))], -1) \
        if s is None else s
    return _npz(imgname=names, S=s)


def _ted(skeleton=None, gesture_type="Beat") -> bytes:
    sk = np.random.default_rng(0).normal(0, 0.3, (10, 25, 3)).astype(np.float32) if skeleton is None else skeleton
    d = {"vid_id": ["v1"], "gesture_id": ["v1_c1_0"], "gesture_type": [gesture_type], "start_frame_no": [0],
         "end_frame_no": [10], "text": ["so we"], "remark": [None], "word_timestamp": [[["so", 0.0, 0.2]]],
         "skeletons": [sk]}
    return pickle.dumps(d, protocol=4)


def _yoon(value=1.0, start=0, vid="v1") -> bytes:
    return pickle.dumps([{"vid": vid, "clips": [{"start_frame_no": start, "end_frame_no": 2,
                                                  "skeletons": [[value] * 24, [1.0] * 24],
                                                  "words": [["so", 0, 1]]}]}], protocol=4)


YOON = _yoon()


# -- readers: (file name, valid sample, call(path)) -------------------------------------------------------
def _openpose_file(p):
    from tgt_dataset.ingest.openpose import read_frame_file
    return read_frame_file(p, 0)


def _openpose_folder(p):
    from tgt_dataset.ingest.openpose import read_openpose_folder
    return read_openpose_folder(p.parent)


def _gentle(p):
    from tgt_dataset.ingest.words import read_word_file
    return read_word_file(p, "gentle")


def _textgrid(p):
    from tgt_dataset.ingest.words import read_word_file
    return read_word_file(p)


def _mturk(p):
    from annotation.mturk import read_batch
    return read_batch(p)


def _kinect(p):
    from tgt_dataset.ingest.kinect import read_kinect_csv
    return read_kinect_csv(p)


def _bvh(p):
    from tgt_dataset.ingest.bvh import read_bvh
    return read_bvh(p)


def _adapter(module: str, p):
    import importlib

    from tgt_dataset.ingest.common import IngestParams, Job
    mod = importlib.import_module(f"tgt_dataset.ingest.{module}")
    return mod.load_clips(Job(module, "x", (("file", str(p)),)), IngestParams(module))


def _h36m_reader(p):
    return _adapter("h36m", p)


def _ted_reader(p):
    return _adapter("ted_gesture_type", p)


def _yoon_reader(p):
    return _adapter("yoon", p)


def _corpus_reader(p):
    from tgt_dataset.corpus import read_corpus
    c = read_corpus(p.parents[1] if p.parent.name == "poses" else p.parent)
    return c.load()


READERS = {
    "openpose_file": ("v_000000000000_keypoints.json", _openpose(), _openpose_file),
    "openpose_folder": ("v_000000000000_keypoints.json", _openpose(), _openpose_folder),
    "gentle": ("talk.json", GENTLE, _gentle),
    "textgrid": ("talk.TextGrid", TEXTGRID, _textgrid),
    "mturk": ("batch_results.csv", MTURK, _mturk),
    "kinect": ("capture.csv", KINECT, _kinect),
    "bvh": ("take.bvh", BVH, _bvh),
    "h36m": ("S1.npz", _h36m(), _h36m_reader),
    "ted_pickle": ("ted_gesture_type.pickle", _ted(), _ted_reader),
    "yoon_pickle": ("ted_train.pickle", YOON, _yoon_reader),
    # the corpus artifact: one of its files is replaced by the hostile content
    "corpus_table": ("segments.parquet", None, _corpus_reader),
    "corpus_stage": ("_stage.json", None, _corpus_reader),
    "corpus_poses": ("poses/talk0_0.npz", None, _corpus_reader),
}
# content whose start is right for the format (oversized: the rest of the file is sparse NUL bytes)
HEADS = {"openpose_file": b'{"people": [', "openpose_folder": b'{"people": [', "gentle": b'{"words": [',
         "textgrid": TEXTGRID[:60], "mturk": MTURK_HEAD.encode(), "kinect": KINECT[:40], "bvh": BVH[:40],
         "h36m": b"PK\x03\x04", "ted_pickle": b"\x80\x04\x95", "yoon_pickle": b"\x80\x04\x95",
         "corpus_table": b"PAR1", "corpus_stage": b'{"stage": "ingest", ', "corpus_poses": b"PK\x03\x04"}
# more than the reader's cap (input_guard.CAPS; the corpus's own files: above any sane artifact file)
OVERSIZE = {"openpose_file": 40 * MB, "openpose_folder": 40 * MB, "gentle": 200 * MB, "textgrid": 200 * MB,
            "mturk": 300 * MB, "kinect": 600 * MB, "bvh": 600 * MB, "h36m": 5 << 30, "ted_pickle": 9 << 30,
            "yoon_pickle": 9 << 30, "corpus_table": 5 << 30, "corpus_stage": 200 * MB, "corpus_poses": 5 << 30}


def _nan(reader: str) -> bytes | None:
    """A file of the right layout holding NaN where a number belongs (None: NaN is valid data there)."""
    if reader.startswith("openpose"):
        return _openpose().replace(b"0.9", b"NaN", 1)
    if reader == "gentle":
        return GENTLE.replace(b'"start": 0.0', b'"start": NaN', 1)
    if reader == "textgrid":
        return TEXTGRID.replace(b"xmax = 1\n", b"xmax = nan\n", 1)
    if reader == "kinect":
        return _kinect_row(130_000_000_000, "nan").encode()
    if reader == "bvh":
        return BVH.replace(b"0 90 0 0 0 0 0 0 0\n", b"0 nan 0 0 0 0 0 0 0\n", 1)
    if reader == "h36m":
        s = np.ones((3, 17, 4))
        s[1, 3, 0] = np.nan
        return _h36m(s)
    if reader == "yoon_pickle":
        return _yoon(float("nan"))
    return None  # MTurk cells are text; NaN in TED skeletons and corpus poses means a missing joint


def _wrong_layout(reader: str) -> bytes:
    """A real file of another format, with this reader's file name."""
    return {"openpose_file": GENTLE, "openpose_folder": GENTLE, "gentle": _openpose(), "textgrid": GENTLE,
            "mturk": KINECT, "kinect": MTURK, "bvh": TEXTGRID, "h36m": _npz(a=np.zeros(3), b=np.ones(2)),
            "ted_pickle": YOON, "yoon_pickle": _ted(), "corpus_table": _npz(a=np.zeros(3)),
            "corpus_stage": GENTLE, "corpus_poses": _h36m()}[reader]


def _huge_token(reader: str) -> bytes | None:
    """A file of the right layout with one 1 MB value where the reader may quote it."""
    big = "Q" * MB
    make = {"gentle": lambda: GENTLE.replace(b'"start": 0.0', b'"start": "' + big.encode() + b'"', 1),
            "textgrid": lambda: TEXTGRID.replace(b'"IntervalTier"', b'"' + big.encode() + b'"', 1),
            "mturk": lambda: (MTURK_HEAD + "H1,A1,W1,Submitted,30,,c1,x,EXTRA" + big + "\n").encode(),
            "kinect": lambda: _kinect_row(130_000_000_000).replace("0.5", big, 1).encode(),
            "bvh": lambda: BVH.replace(b"JOINT Chest", b"JOINT Chest\n  " + big.encode(), 1),
            "openpose_file": lambda: json.dumps({"people": [{"pose_keypoints_2d": [big]}]}).encode(),
            "openpose_folder": lambda: json.dumps({"people": [{"pose_keypoints_2d": [big]}]}).encode(),
            "h36m": lambda: _npz(imgname=np.array([big]), S=np.ones((1, 17, 4))),
            "ted_pickle": lambda: _ted(gesture_type=big),
            "yoon_pickle": lambda: _yoon(start="x", vid=big)}
    return make[reader]() if reader in make else None


# cases a reader accepts by design, and the test that checks what it does instead
ACCEPTED = {("mturk", "truncated"): "kept and warned: test_mturk_file_cut_mid_row_is_kept_and_warned"}


def _deep(reader: str) -> bytes | None:
    """JSON nested 100 000 levels deep (the parser gives up with RecursionError)."""
    if reader.startswith("openpose") or reader == "gentle":
        return b"[" * 100_000
    return None


KINDS = ("empty", "truncated", "nul", "random", "nan", "huge_token", "deep_nesting", "wrong_layout")


def _content(reader: str, kind: str) -> bytes | None:
    sample = READERS[reader][1]
    if kind == "empty":
        return b""
    if kind == "truncated":
        return None if sample is None else sample[: len(sample) // 2]
    if kind == "nul":
        return b"\x00" * 4096
    if kind == "random":
        return np.random.default_rng(abs(hash(reader)) % 2**32).bytes(4096)
    if kind == "nan":
        return _nan(reader)
    if kind == "huge_token":
        return _huge_token(reader)
    if kind == "deep_nesting":
        return _deep(reader)
    return _wrong_layout(reader)


# -- the corpus artifact the corpus readers start from ------------------------------------------------------
def make_corpus(folder: Path) -> Path:
    from tgt_dataset.testing import tiny_corpus

    return tiny_corpus(folder, videos=1, stage="ingest")  # one segment, talk0_0, with a 3D stream


def place(tmp: Path, reader: str, content: bytes | None = None, size: int | None = None) -> Path:
    """Write `content` (then extend to `size` with sparse NUL bytes) where `reader` reads it."""
    name = READERS[reader][0]
    if reader.startswith("corpus"):
        make_corpus(tmp / "corpus")
        p = tmp / "corpus" / name
    else:
        p = tmp / "in" / name
    p.parent.mkdir(parents=True, exist_ok=True)
    with open(p, "wb") as f:
        f.write(content or b"")
        if size is not None:
            f.truncate(size)
    return p


def _listing(root: Path) -> set[str]:
    return {str(q.relative_to(root)) for q in root.rglob("*")}


def _named(reader: str, p: Path) -> list[str]:
    """Paths a message about `p` may name: the file; for a folder reader the folder; for the corpus its root."""
    if reader.startswith("corpus"):
        return [str(p.parents[1] if p.parent.name == "poses" else p.parent)]
    return [str(p), str(p.parent)] if reader == "openpose_folder" else [str(p)]


def check_clear_error(e: BaseException, p: Path, reader: str) -> str:
    msg = str(e)
    assert isinstance(e, TgtError), f"{type(e).__name__}: {msg[:300]}"
    assert any(n in msg for n in _named(reader, p)), f"the message does not name {p}: {msg[:300]}"
    assert len(msg) <= len(str(p)) + MAX_MESSAGE, f"{len(msg)} characters: {msg[:300]}..."
    assert msg.isprintable(), f"control characters in the message: {msg[:300]!r}"
    return msg


CASES = [(r, k) for r in READERS for k in KINDS]


@pytest.mark.parametrize("reader, kind", CASES, ids=[f"{r}-{k}" for r, k in CASES])
def test_hostile_file_gives_one_clear_line(tmp_path, reader, kind):
    if (reader, kind) in ACCEPTED:
        pytest.skip(ACCEPTED[reader, kind])
    content = _content(reader, kind)
    if content is None:
        pytest.skip(f"{kind} does not apply to {reader} (see _content)")
    p = place(tmp_path, reader, content)
    before = _listing(tmp_path)
    with pytest.raises(Exception) as e:
        READERS[reader][2](p)
    check_clear_error(e.value, p, reader)
    assert _listing(tmp_path) == before  # nothing written, nothing left behind


def test_valid_samples_are_read(tmp_path):
    """The samples the hostile cases start from are good files: the errors come from what was changed."""
    for reader in READERS:
        d = tmp_path / reader
        p = place(d, reader, READERS[reader][1]) if READERS[reader][1] is not None else \
            make_corpus(d / "corpus") / READERS[reader][0]
        assert READERS[reader][2](p) is not None


def test_mturk_file_cut_mid_row_is_kept_and_warned(tmp_path, caplog):
    p = place(tmp_path, "mturk", MTURK[:-12])
    with caplog.at_level("WARNING"):
        b = _mturk(p)
    assert b.truncated == 2 and len(b.table) == 1
    assert any(str(p) in r.getMessage() and "line 2" in r.getMessage() for r in caplog.records)


def test_mturk_answers_nested_too_deeply_are_kept_as_answer_problems(tmp_path):
    from annotation.judgements import import_results
    from annotation.workers import FilterParams

    deep = "[" * 100_000
    p = place(tmp_path, "mturk", (MTURK_HEAD.replace("Input.clip_id", "Input.clip_id,Input.transcript") +
                                  f'H1,A1,W1,Submitted,30,100% (200/200),c1,"{deep}","{deep}"\n').encode())
    j, _, report, s = import_results(p, None, FilterParams())
    assert s["assignments"] == 1 and j["filtered"].all()
    assert "nested too deeply" in j["answer_problem"].iloc[0]


# -- oversized (sparse) and NUL files: refused, and the memory stays bounded (measured in a subprocess) ----
_PROBE = r"""
import importlib.util, json, sys
from pathlib import Path
spec = importlib.util.spec_from_file_location("fuzz", Path(sys.argv[1]) / "tests" / "core" / "test_fuzz_readers.py")
t = importlib.util.module_from_spec(spec)
spec.loader.exec_module(t)


def status_kb(key):
    for line in open("/proc/self/status"):
        if line.startswith(key + ":"):
            return int(line.split()[1])


out = {}
for reader, path in json.loads(sys.argv[2]).items():
    # reset the peak RSS to the current RSS (Linux >= 4.0), so each read's own peak is measured
    with open("/proc/self/clear_refs", "w") as f:
        f.write("5")
    base = status_kb("VmRSS")
    try:
        t.READERS[reader][2](Path(path))
        msg, kind = None, None
    except Exception as e:
        msg, kind = str(e), type(e).__name__
    out[reader] = {"message": msg, "type": kind, "grew_kb": status_kb("VmHWM") - base}
print(json.dumps(out))
"""
MEMORY_BOUND_KB = 64 * 1024  # peak memory a refused file may add


def _probe(files: dict[str, Path]) -> dict:
    if not Path("/proc/self/clear_refs").exists():
        pytest.skip("peak memory per read needs Linux's /proc/self/clear_refs")
    # warm up the imports so the measured growth is the read alone
    warm = {r: str(p) for r, p in files.items()}
    code = ("import numpy, pandas, pyarrow.parquet, annotation.mturk, tgt_dataset.corpus, tgt_dataset.ingest.h36m, "
            "tgt_dataset.ingest.ted_gesture_type, tgt_dataset.ingest.yoon, tgt_dataset.ingest.bvh, "
            "tgt_dataset.ingest.kinect, tgt_dataset.ingest.openpose, tgt_dataset.ingest.words\n" + _PROBE)
    r = subprocess.run([sys.executable, "-c", code, str(ROOT), json.dumps(warm)], capture_output=True, text=True,
                       timeout=300, cwd=ROOT)
    assert r.returncode == 0, r.stderr[-2000:]
    return json.loads(r.stdout.strip().splitlines()[-1])


@pytest.fixture(scope="module")
def oversized(tmp_path_factory):
    root = tmp_path_factory.mktemp("oversized")
    files = {r: place(root / r, r, HEADS[r], OVERSIZE[r]) for r in READERS}
    return files, _probe(files)


@pytest.fixture(scope="module")
def nul_files(tmp_path_factory):
    root = tmp_path_factory.mktemp("nul")
    files = {r: place(root / r, r, b"", 64 * MB) for r in READERS}
    return files, _probe(files)


# tgt_dataset/artifacts.py (read_stage) reads _stage.json whole; not this change's file to edit: the fix is a
# `sniff_text(<folder>/_stage.json, "stage_json", expect=r"\{")` before it. strict: the day it is fixed these fail.
MEMORY_READERS = READERS


@pytest.mark.parametrize("reader", MEMORY_READERS)
def test_oversized_file_is_refused_with_bounded_memory(oversized, reader):
    files, res = oversized
    r = res[reader]
    assert r["type"] in ("InputError", "TgtError"), r
    check_clear_error(_Msg(r["message"]), files[reader], reader)
    assert r["grew_kb"] < MEMORY_BOUND_KB, f"{reader}: peak memory grew by {r['grew_kb'] // 1024} MB"


@pytest.mark.parametrize("reader", MEMORY_READERS)
def test_64mb_of_nul_bytes_is_refused_with_bounded_memory(nul_files, reader):
    files, res = nul_files
    r = res[reader]
    assert r["type"] in ("InputError", "TgtError"), r
    check_clear_error(_Msg(r["message"]), files[reader], reader)
    assert r["grew_kb"] < MEMORY_BOUND_KB, f"{reader}: peak memory grew by {r['grew_kb'] // 1024} MB"


class _Msg(TgtError):
    """A message that came back from the probe subprocess (its type was checked there)."""


# -- through the command line: one line, no traceback, nothing left behind -----------------------------------
def _tgt(args: list[str], cwd: Path) -> tuple[subprocess.CompletedProcess, int]:
    """Run `tgt` in a fresh wrapper process; returns the result and the peak memory of tgt (kB)."""
    wrapper = ("import resource, subprocess, sys; r = subprocess.run(sys.argv[1:], capture_output=True, text=True); "
               "sys.stdout.write(r.stdout); sys.stderr.write(r.stderr); "
               "print('MAXRSS', resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss, file=sys.stderr); "
               "sys.exit(r.returncode)")
    env = {**os.environ, "PYTHONWARNINGS": "ignore"}
    r = subprocess.run([sys.executable, "-c", wrapper, str(TGT), *args], capture_output=True, text=True, cwd=cwd,
                       timeout=180, env=env)
    lines = r.stderr.splitlines()
    rss = int(lines[-1].split()[1])
    r.stderr = "\n".join(lines[:-1])
    return r, rss


CLI_CASES = {
    "annotate_import_nul": (["annotate", "import", "results={p}", "out={out}"], "mturk", "nul200"),
    "ingest_gentle_random": (["ingest", "source=gentle", "input={p}", "out={out}", "workers=1"], "gentle", "random"),
    "ingest_bvh_oversized": (["ingest", "source=bvh", "input={p}", "out={out}", "workers=1"], "bvh", "oversized"),
}


@pytest.mark.parametrize("case", list(CLI_CASES))
def test_command_line_prints_one_line_and_leaves_nothing(tmp_path, case):
    if not TGT.exists():
        pytest.skip(f"{TGT} is not installed (the venv's console script)")
    args, reader, kind = CLI_CASES[case]
    if kind == "nul200":
        p = place(tmp_path, reader, b"", 200 * MB)  # the file: 200 MB of NUL bytes (sparse)
    elif kind == "oversized":
        p = place(tmp_path, reader, HEADS[reader], OVERSIZE[reader])
    else:
        p = place(tmp_path, reader, _content(reader, kind))
    out = tmp_path / "work" / "out"
    out.parent.mkdir()
    r, rss_kb = _tgt([a.format(p=p, out=out) for a in args], tmp_path)
    err = r.stderr.strip()
    assert r.returncode == 1, (r.returncode, err[-2000:])
    assert "Traceback" not in err, err[-2000:]
    errors = [ln for ln in err.splitlines() if ln.startswith("tgt: error: ")]
    assert len(errors) == 1 and err.splitlines()[-1] == errors[0], err[-2000:]  # progress lines may come first
    assert str(p) in errors[0] and len(errors[0]) < len(str(p)) + MAX_MESSAGE + 20, errors[0][:400]
    assert all(len(ln) < 1000 for ln in err.splitlines()), "an unbounded line on the console"
    assert not out.exists() and list(out.parent.iterdir()) == []  # no artifact, no hidden temporary folder
    assert rss_kb < 1024 * 1024, f"tgt peaked at {rss_kb // 1024} MB"  # the import itself takes ~200 MB
