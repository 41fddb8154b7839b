"""`tgt laban` on corpus segments and its file handling."""

import numpy as np
import pytest

from tgt_dataset.errors import TgtError
from tgt_dataset.motion import stage
from tgt_dataset.motion.laban import state_code
from tgt_dataset.motion.playback import play_score
from tgt_dataset.motion.scores import Score, read_score
from tgt_dataset.records import PoseSequence
from tgt_dataset.testing import tiny_corpus_data, with_streams, write_corpus_artifact


def cfg(**kw):
    base = {"input": None, "output": None, "algorithm": "total", "segment": None, "window": 31, "sigma": 5,
            "body_frame": "per_frame", "format": "laban_json", "overwrite": False, "include_first": False}
    base.update(kw)
    return base


@pytest.fixture
def corpus(tmp_path):
    """A corpus artifact of two segments, the first's 3D stream a played-back score (so its true symbols are
    known) -> (corpus, that segment's id, the score)."""
    fwd_high, right_normal = state_code("Forward", "High"), state_code("Right", "Normal")
    place_low = state_code("Place", "Low")
    truth = Score.from_states("t", [0, 1000, 2000, 3000],
                              [[place_low] * 4, [fwd_high, fwd_high, place_low, place_low],
                               [right_normal, right_normal, place_low, place_low], [place_low] * 4])
    _, pos = play_score(truth, times_ms=np.arange(0, 3001, 40.0))  # 25 fps
    pos[10, 7] = np.nan  # a missing left wrist gets filled
    data = tiny_corpus_data(videos=2)
    played = with_streams(data, {"3d": PoseSequence(pos, 25.0, "canonical", "root_rel_m")})
    return write_corpus_artifact(tmp_path / "corpus", played), data.segments[0].id, truth


def test_corpus_segment(corpus, tmp_path, capsys):
    d, sid, truth = corpus
    out = tmp_path / f"{sid}.json"
    stage.laban_command(cfg(input=str(d), segment=sid, output=str(out)))
    s = read_score(out)
    assert capsys.readouterr().out.strip() == f"wrote {out}: {len(s)} keyframes over 76 frames"
    assert s.times_ms[-1] == 3000 and s.times_ms[1] % 40 == 0  # frame times from fps
    # the poses held at 1 s and 2 s are found with their symbols
    for t, want in ((1000, truth.limbs[1]), (2000, truth.limbs[2])):
        near = np.abs(s.times_ms - t) <= 200
        assert near.any(), t
        assert any((s.limbs[i] == want).all() for i in np.flatnonzero(near)), t


def test_formats_and_overwrite(corpus, tmp_path):
    d, sid, _ = corpus
    out = tmp_path / "seg.txt"
    with pytest.raises(TgtError, match="format=laban_txt"):
        stage.laban_command(cfg(input=str(d), segment=sid, output=str(out)))
    stage.laban_command(cfg(input=str(d), segment=sid, output=str(out), format="auto"))
    assert out.read_text().startswith("#0\nStart Time:")
    with pytest.raises(TgtError, match="overwrite=true"):
        stage.laban_command(cfg(input=str(d), segment=sid, output=str(out), format="auto"))
    stage.laban_command(cfg(input=str(d), segment=sid, output=str(out), format="auto", overwrite=True))
    gb = tmp_path / "seg.gesturebot.json"
    stage.laban_command(cfg(input=str(d), segment=sid, output=str(gb), format="auto", algorithm="naive"))
    assert len(read_score(gb)) == 76


def test_input_errors(corpus, tmp_path):
    d, sid, _ = corpus
    with pytest.raises(TgtError, match="segment=<id>"):
        stage.laban_command(cfg(input=str(d), output=str(tmp_path / "x.json")))
    with pytest.raises(TgtError, match="does not exist"):
        stage.laban_command(cfg(input=str(tmp_path / "none.csv"), output=str(tmp_path / "x.json")))
    with pytest.raises(TgtError, match="parallel"):
        stage.laban_command(cfg(input=str(d), segment=sid, output=str(tmp_path / "x.json"), algorithm="parallel"))
    assert not (tmp_path / "x.json").exists()


def test_real_corpus_artifact(tmp_path, capsys):
    """Through the corpus reader itself: a Kinect-skeleton 3D stream in a corpus artifact."""
    from tgt_dataset.skeletons import canonical_to_kinect

    up, place_low = state_code("Place", "High"), state_code("Place", "Low")
    truth = Score.from_states("t", [0, 1000, 2000], [[place_low] * 4, [up, up, place_low, place_low],
                                                      [place_low] * 4])
    _, canon = play_score(truth, times_ms=np.arange(0, 2001, 1000 / 30))
    kinect = canonical_to_kinect(canon)  # Kinect joint order and camera axes
    seq = PoseSequence(positions=kinect, fps=30.0, skeleton="kinect_v2", space="camera_m")
    write_corpus_artifact(tmp_path / "corpus", with_streams(tiny_corpus_data(videos=1), {"3d": seq}), "ingest")
    out = tmp_path / "talk0_0.json"
    stage.laban_command(cfg(input=str(tmp_path / "corpus"), segment="talk0_0", output=str(out)))
    s = read_score(out)
    assert "over 61 frames" in capsys.readouterr().out
    near = np.flatnonzero(np.abs(s.times_ms - 1000) <= 150)
    assert any((s.limbs[i] == truth.limbs[1]).all() for i in near)


def test_unmeasurable_frames_are_written_place_low():
    from tgt_dataset.motion.laban import KINECT_JOINTS
    pos = np.zeros((40, 25, 3))  # no body: every limb is NaN geometry
    s = stage.laban_score(1 + 33.0 * np.arange(40), pos, KINECT_JOINTS, "empty")
    assert (s.limbs == state_code("Place", "Low")).all()


def test_bad_parameters_are_one_line_errors(corpus, tmp_path):
    d, sid, _ = corpus
    for bad in ({"window": 30}, {"sigma": 0}, {"body_frame": "every"}, {"format": "bvh"}):
        with pytest.raises(TgtError):
            stage.laban_command(cfg(input=str(d), segment=sid, output=str(tmp_path / "x.json"), **bad))
