"""Training loop: each epoch draws fresh virtual cameras and detector noise for randomly chosen training
poses; validation uses a fixed set of views of held-out speakers/files; early stopping on validation MPJPE."""

from __future__ import annotations

import copy
import logging
import time
import warnings
from dataclasses import asdict, dataclass

import numpy as np
import torch
from tqdm import tqdm

from tgt_dataset.errors import TgtError

from .augment import Augment, augment_poses
from .cameras import CameraRanges
from .data import (NO_NOISE, OUT_IDX, MotionClip, Noise, Standardiser, Views, make_views, network_inputs,
                   network_targets, pool_frames)
from .metrics import mpjpe
from .model import Lifter, apply_max_norm, resolve_device

log = logging.getLogger(__name__)


@dataclass(frozen=True)
class TrainParams:
    hidden: int = 1024  # units per layer (Martinez et al.: 1024)
    blocks: int = 2  # residual blocks
    linear_skip: bool = False  # add a linear 2D -> 3D path beside the network (not in Martinez et al.)
    residual: bool = True  # predict the correction to the 2D back-projection (not in Martinez et al.)
    xy_from_2d: bool = True  # at use, x, y of seen joints from the 2D, depth from the network (not in M. et al.)
    dropout: float = 0.5
    max_norm: float = 1.0  # max L2 norm of each weight row; 0 turns the constraint off
    lr: float = 1e-3  # Adam
    lr_decay: float = 0.96  # multiplied in every decay_steps steps
    decay_steps: int = 2000
    batch_size: int = 64
    steps_per_epoch: int = 500
    max_epochs: int = 40
    patience: int = 5  # epochs without a better validation MPJPE before stopping
    min_delta_mm: float = 0.1  # what counts as better
    val_poses: int = 4000  # fixed validation views
    stat_poses: int = 20000  # views drawn to compute the z-score statistics
    max_fps: float = 25.0  # thin high-rate mocap to about this rate
    seed: int = 0
    device: str = "auto"

    def __post_init__(self):
        for k in ("hidden", "batch_size", "steps_per_epoch", "max_epochs", "val_poses", "stat_poses", "decay_steps"):
            if int(getattr(self, k)) < 1:
                raise TgtError(f"train lifter: {k} must be at least 1, got {getattr(self, k)}")
        if self.patience < 1:
            raise TgtError(f"train lifter: patience must be at least 1, got {self.patience}")


def views_to_arrays(views: Views, std: Standardiser, base: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """-> z-scored inputs, z-scored targets (minus `base`, NaN -> 0), and the target mask (what to train on)."""
    x = std.inputs(network_inputs(views.uv))
    y_raw = network_targets(views.target - base)
    mask = np.isfinite(y_raw)
    y = np.nan_to_num(std.outputs(np.where(mask, y_raw, std.out_mean)))
    return x, y, mask.astype(np.float32)


def _val_mpjpe_mm(lifter: Lifter, views: Views) -> float:
    pred = lifter.predict(views.uv)
    return 1000.0 * mpjpe(pred, views.target, views.measured)[0]


def record_epoch(history: dict, bar, epoch: int, train_loss: float, val_mm: float, val_clean_mm: float,
                 lr: float, t0: float) -> None:
    """Append one epoch to the training history (both lifter models), show it, and stop on a diverged loss."""
    history["epoch"].append(epoch + 1)
    history["train_loss"].append(train_loss)
    history["val_mpjpe_mm"].append(val_mm)
    history["val_clean_mpjpe_mm"].append(val_clean_mm)
    history["lr"].append(lr)
    history["seconds"].append(time.perf_counter() - t0)
    bar.set_postfix(loss=f"{train_loss:.3f}", val_mm=f"{val_mm:.1f}")
    if not np.isfinite(train_loss):
        raise TgtError(f"train lifter: loss became {train_loss} at epoch {epoch + 1}; "
                       "lower lr or check the training data")


def train_lifter(train_clips: list[MotionClip], val_clips: list[MotionClip], params: TrainParams,
                 ranges: CameraRanges = CameraRanges(), noise: Noise = Noise(), augment: Augment = Augment(),
                 progress: bool = True) -> tuple[Lifter, dict]:
    """Train on projected 3D motion. Returns the best lifter (lowest validation MPJPE) and the history
    (per epoch: train loss, validation MPJPE in mm, learning rate, seconds)."""
    device = resolve_device(params.device)
    rng = np.random.default_rng(params.seed)
    torch.manual_seed(params.seed)
    poses, measured = pool_frames(train_clips, params.max_fps)
    val_poses, val_measured = pool_frames(val_clips, params.max_fps)
    log.info("training on %d poses from %d clips, validating on %d poses from %d clips",
             len(poses), len(train_clips), len(val_poses), len(val_clips))

    idx = rng.integers(0, len(poses), params.stat_poses)
    stat_views = make_views(augment_poses(poses[idx], rng, augment), measured[idx], rng, ranges, noise)
    trained = np.isfinite(stat_views.target).all(-1).any(0)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)  # a joint no pose has (it is never output)
        mean_pose = np.nan_to_num(np.nanmean(stat_views.target, axis=0))
    lifter = Lifter.new(params.hidden, params.blocks, params.dropout, None, trained[OUT_IDX], mean_pose,
                        params.residual, device, params.linear_skip)
    std = Standardiser.fit(network_inputs(stat_views.uv),
                           network_targets(stat_views.target - lifter.base(stat_views.uv)))
    lifter.standardiser = std
    lifter.xy_from_2d = params.xy_from_2d
    lifter.extras["train"] = {"params": asdict(params), "cameras": ranges.as_dict(), "noise": asdict(noise),
                              "augment": asdict(augment)}

    vrng = np.random.default_rng(params.seed + 7919)
    vi = vrng.choice(len(val_poses), size=min(params.val_poses, len(val_poses)), replace=False)
    val_views = make_views(val_poses[vi], val_measured[vi], vrng, ranges, noise)
    val_clean = make_views(val_poses[vi], val_measured[vi], np.random.default_rng(params.seed + 104729),
                           ranges, NO_NOISE)

    net = lifter.net
    fused = {"fused": True} if device.type in ("cpu", "cuda") else {}
    opt = torch.optim.Adam(net.parameters(), lr=params.lr, **fused)
    sched = torch.optim.lr_scheduler.LambdaLR(
        opt, lambda step: params.lr_decay ** (step // params.decay_steps))
    apply_max_norm(net, params.max_norm)

    history = {"epoch": [], "train_loss": [], "val_mpjpe_mm": [], "val_clean_mpjpe_mm": [], "lr": [], "seconds": []}
    best, best_state, since_best = float("inf"), None, 0
    t0 = time.perf_counter()
    bar = tqdm(range(params.max_epochs), desc="train lifter", unit="epoch", disable=not progress)
    for epoch in bar:
        pick = rng.integers(0, len(poses), params.steps_per_epoch * params.batch_size)
        batch = augment_poses(poses[pick], rng, augment)
        views = make_views(batch, measured[pick], rng, ranges, noise)
        x, y, m = views_to_arrays(views, std, lifter.base(views.uv))
        x, y, m = (torch.from_numpy(a).to(device) for a in (x, y, m))
        net.train()
        total = 0.0
        for s in range(params.steps_per_epoch):
            sl = slice(s * params.batch_size, (s + 1) * params.batch_size)
            opt.zero_grad(set_to_none=True)
            err = (net(x[sl]) - y[sl]) ** 2 * m[sl]
            loss = err.sum() / m[sl].sum().clamp(min=1.0)
            loss.backward()
            opt.step()
            sched.step()
            apply_max_norm(net, params.max_norm)
            total += float(loss.detach())
        val = _val_mpjpe_mm(lifter, val_views)
        record_epoch(history, bar, epoch, total / params.steps_per_epoch, val, _val_mpjpe_mm(lifter, val_clean),
                     opt.param_groups[0]["lr"], t0)
        if val < best - params.min_delta_mm:
            best, best_state, since_best = val, copy.deepcopy(net.state_dict()), 0
        else:
            since_best += 1
            if since_best >= params.patience:
                log.info("early stop after epoch %d: no better validation MPJPE for %d epochs", epoch + 1,
                         params.patience)
                break
    bar.close()
    if best_state is not None:
        net.load_state_dict(best_state)
    net.eval()
    history["best_epoch"] = int(history["epoch"][int(np.argmin(history["val_mpjpe_mm"]))])
    history["best_val_mpjpe_mm"] = float(best)
    history["stopped_early"] = len(history["epoch"]) < params.max_epochs
    history["train_poses"], history["val_poses"] = int(len(poses)), int(len(vi))
    return lifter, history


def plot_history(history: dict, path) -> None:
    """Loss curve picture: training loss (z-score MSE) and validation MPJPE per epoch."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(7, 4), dpi=100)
    ax.plot(history["epoch"], history["train_loss"], "o-", color="tab:blue", ms=3, label="train loss")
    ax.set_xlabel("epoch")
    ax.set_ylabel("train loss (MSE of z-scored joints)", color="tab:blue")
    ax2 = ax.twinx()
    ax2.plot(history["epoch"], history["val_mpjpe_mm"], "s-", color="tab:red", ms=3, label="val MPJPE (noisy 2D)")
    ax2.plot(history["epoch"], history["val_clean_mpjpe_mm"], "^--", color="tab:orange", ms=3,
             label="val MPJPE (exact 2D)")
    ax2.axvline(history["best_epoch"], color="grey", lw=0.8, ls=":")
    ax2.set_ylabel("validation MPJPE (mm)", color="tab:red")
    ax2.legend(loc="upper right", fontsize=8)
    ax.set_title(f"lifter training: best val MPJPE {history['best_val_mpjpe_mm']:.1f} mm "
                 f"at epoch {history['best_epoch']}")
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)
