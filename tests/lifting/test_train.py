import pytest

from tgt_dataset.errors import TgtError
from tgt_dataset.lifting.data import read_motion_corpus, split_clips
from tgt_dataset.lifting.evaluate import evaluate_lifter, format_table
from tgt_dataset.lifting.train import TrainParams, plot_history
from tgt_dataset.testing import tiny_lifter as train_tiny_lifter


def test_tiny_lifter_learns(tiny_lifter, motion_corpus):
    lifter, h = tiny_lifter
    assert len(h["epoch"]) >= 2 and h["val_mpjpe_mm"][-1] < h["val_mpjpe_mm"][0]
    assert h["train_loss"][-1] < h["train_loss"][0]
    _, val = split_clips(read_motion_corpus(motion_corpus), 0.3, 0)
    res = evaluate_lifter(lifter, val, max_poses=500, chunk_frames=25)  # 1-s pieces: several cameras
    # even a 64-unit network after a few seconds knows more than the mean pose
    assert res.mpjpe_mm["lifter"] < res.mpjpe_mm["mean pose"]
    assert res.p_mpjpe_mm["lifter"] < res.p_mpjpe_mm["mean pose"]
    table = format_table(res)
    assert "l_wrist" in table and any(line.startswith("mean ") for line in table.splitlines())
    assert any(line.startswith("MPJVE mm/f") for line in table.splitlines())


def test_training_is_seeded(motion_corpus):
    _, a = train_tiny_lifter(motion_corpus, max_epochs=1, steps_per_epoch=20)
    _, b = train_tiny_lifter(motion_corpus, max_epochs=1, steps_per_epoch=20)
    assert a["train_loss"] == b["train_loss"] and a["val_mpjpe_mm"] == b["val_mpjpe_mm"]


def test_early_stopping_when_nothing_improves(motion_corpus):
    _, h = train_tiny_lifter(motion_corpus, lr=0.0, max_epochs=10, patience=2, steps_per_epoch=10)
    assert h["stopped_early"] and len(h["epoch"]) == 3 and h["best_epoch"] == 1


def test_loss_picture(tmp_path, tiny_lifter):
    _, h = tiny_lifter
    plot_history(h, tmp_path / "loss.png")
    assert (tmp_path / "loss.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_bad_params():
    with pytest.raises(TgtError, match="batch_size"):
        TrainParams(batch_size=0)
