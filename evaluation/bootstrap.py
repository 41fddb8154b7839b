"""Intervals for `tgt eval motion`: every measure recomputed on clips drawn with replacement (a paired bootstrap:
one draw of clip indices serves every system and the truth), so a difference between two systems comes with a
95 % interval that says whether it holds beyond the choice of clips; and the raw-feature Fréchet distances FGD_g
(static poses) and FGD_k (velocities) on a fixed number of frames, so their values do not move with clip count.

Per clip, each system keeps sufficient statistics (`ClipStats`): its mean acceleration and jerk, its joint-speed
counts, its FGD autoencoder features, its root-relative poses and velocities; a measure of a draw pools them over
the drawn clips exactly as the point estimate pools all clips. Pure numpy (the FGD features come in computed)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from . import metrics as M

# measures where lower is better, as `comparisons` reads them; acceleration and jerk are compared by their
# distance to the truth's (|log(system / truth)|)
LOWER_IS_BETTER = ("fgd", "fgd_g", "fgd_k", "speed_hellinger", "acceleration_error", "jerk_error")
# appropriateness (evaluation/appropriateness.py): higher is better; type_f1_gap = type_f1 - type_f1_mismatched
HIGHER_IS_BETTER = ("type_f1_words", "type_f1", "type_f1_gap", "concept_accuracy")
RAW_FRAMES = 3000  # frames drawn for FGD_g / FGD_k, whatever the clips hold (a Fréchet distance grows as its
# sample shrinks: one count for every system keeps their values comparable)


@dataclass
class ClipStats:
    accel: np.ndarray  # (n,) m/s² per clip
    jerk: np.ndarray  # (n,) m/s³
    speed_counts: np.ndarray  # (n, bins) joint-speed counts
    fgd_features: list[np.ndarray] | None  # per clip (windows, d) autoencoder features, or None (no FGD)
    poses: "Pool"  # per clip (T, 3J) root-relative joint positions, NaN columns dropped
    velocities: "Pool"  # per clip (T-1, 3J) m/s
    # appropriateness counts per clip: "type_f1_words" / "type_f1" / "type_f1_mismatched": (n, 3, 4) confusions,
    # "concept_accuracy": (n, 2) hits and truth gestures (evaluation/appropriateness.py)
    counts: dict | None = None


def root_relative(motion: np.ndarray) -> np.ndarray:
    """(T, J, 3) -> (T, J, 3) positions relative to the frame's first joint (the canonical skeleton's pelvis):
    FGD_g compares poses, not where the body stands."""
    m = np.asarray(motion, np.float64)
    return m - m[:, :1]


def clip_stats(motions: list[np.ndarray], fps: float, fgd_features: list[np.ndarray] | None,
               keep_columns: np.ndarray, counts: dict | None = None) -> ClipStats:
    speed = []
    for m in motions:
        s = M.joint_speeds(m, fps).ravel()
        s = np.clip(s[np.isfinite(s)], M.SPEED_BINS[0], M.SPEED_BINS[-1] - 1e-9)
        speed.append(np.histogram(s, bins=M.SPEED_BINS)[0])
    poses = [root_relative(m).reshape(len(m), -1)[:, keep_columns] for m in motions]
    vel = [np.diff(p, axis=0) * fps for p in poses]
    return ClipStats(np.array([M.average_acceleration(m, fps) for m in motions]),
                     np.array([M.average_jerk(m, fps) for m in motions]), np.asarray(speed, float),
                     fgd_features, Pool(poses), Pool(vel), counts)


def finite_columns(motions: list[np.ndarray]) -> np.ndarray:
    """Indices of the flattened (J*3) coordinates finite in every frame of every motion (a rig without a nose
    leaves the nose out of both sides, as FGD does)."""
    ok = None
    for m in motions:
        f = np.isfinite(np.asarray(m, np.float64).reshape(len(m), -1)).all(axis=0)
        ok = f if ok is None else ok & f
    return np.flatnonzero(ok) if ok is not None else np.zeros(0, int)


def frechet(a: np.ndarray, b: np.ndarray) -> float:
    """Fréchet distance of the Gaussians of two feature sets."""
    if len(a) < 2 or len(b) < 2:  # a draw of clips all shorter than the FGD window
        return float("nan")
    return frechet_of(M.gaussian_of(a), M.gaussian_of(b))


def frechet_of(g1, g2) -> float:
    """Fréchet distance of two Gaussians (mean, covariance); the trace of the matrix square root from the
    eigenvalues of s1 s2 (fast enough for thousands of draws)."""
    if g1 is None or g2 is None:
        return float("nan")
    (mu1, s1), (mu2, s2) = g1, g2
    tr = float(np.sum(np.sqrt(np.clip(np.linalg.eigvals(s1 @ s2).real, 0.0, None))))
    d = mu1 - mu2
    return max(0.0, float(d @ d + np.trace(s1) + np.trace(s2) - 2.0 * tr))


class Pool:
    """Per-clip frames concatenated once, so a draw gathers its frames by index instead of copying clips."""

    def __init__(self, parts: list[np.ndarray]):
        self.all = np.concatenate(parts) if parts else np.zeros((0, 0))
        self.lengths = np.array([len(p) for p in parts], int)
        self.starts = np.concatenate([[0], np.cumsum(self.lengths)[:-1]]).astype(int)


def frames(parts: "Pool | list[np.ndarray]", idx: np.ndarray, n: int, rng) -> np.ndarray:
    """n frames of the clips idx (with repeats): without replacement when they hold n or more, else with
    replacement (every system is scored on the same clips, so on pools of one size)."""
    pool = parts if isinstance(parts, Pool) else Pool(parts)
    lengths = pool.lengths[idx]
    ends = np.cumsum(lengths)
    pick = rng.choice(int(ends[-1]), n, replace=int(ends[-1]) < n)
    k = np.searchsorted(ends, pick, side="right")  # which drawn clip each pick falls in
    offset = pick - (ends[k] - lengths[k])
    return pool.all[pool.starts[idx[k]] + offset]


def gaussians(st: ClipStats, idx: np.ndarray, rng, raw_frames: int = RAW_FRAMES) -> dict:
    """The Gaussians the Fréchet measures compare, of one side on the clips idx."""
    out = {"fgd_g": M.gaussian_of(frames(st.poses, idx, raw_frames, rng)),
           "fgd_k": M.gaussian_of(frames(st.velocities, idx, raw_frames, rng))}
    if st.fgd_features is not None:
        f = np.concatenate([st.fgd_features[i] for i in idx])
        out["fgd"] = M.gaussian_of(f) if len(f) >= 2 else None
    return out


def measures(sys: ClipStats, gt: ClipStats, idx: np.ndarray, rng, raw_frames: int = RAW_FRAMES,
             gt_gaussians: dict | None = None) -> dict:
    """Every measure of one system on the clips `idx` (with repeats), the truth on the same clips (its
    Gaussians drawn first from rng, or given, so that every system of a draw meets the same truth frames)."""
    g_gt = gt_gaussians if gt_gaussians is not None else gaussians(gt, idx, rng, raw_frames)
    g_sys = gaussians(sys, idx, rng, raw_frames)
    accel, jerk = float(np.mean(sys.accel[idx])), float(np.mean(sys.jerk[idx]))
    out = {"acceleration": accel, "jerk": jerk,
           "acceleration_error": abs(float(np.log(accel / max(np.mean(gt.accel[idx]), 1e-12)))),
           "jerk_error": abs(float(np.log(jerk / max(np.mean(gt.jerk[idx]), 1e-12)))),
           "speed_hellinger": M.hellinger(sys.speed_counts[idx].sum(0), gt.speed_counts[idx].sum(0))}
    for k in ("fgd_g", "fgd_k", "fgd"):
        if k in g_sys and k in g_gt:
            out[k] = frechet_of(g_gt[k], g_sys[k])
    out.update(appropriateness(sys.counts, idx))
    return out


def appropriateness(counts: dict | None, idx: np.ndarray) -> dict:
    """The appropriateness measures of the clips idx from their per-clip counts (pooled, as the point value)."""
    from .appropriateness import f1_from_confusion

    out = {}
    for k, arr in (counts or {}).items():
        total = np.asarray(arr)[idx].sum(0)
        if k == "concept_accuracy":
            out[k] = float(total[0] / total[1]) if total[1] else float("nan")
        else:
            out[k] = f1_from_confusion(total)
    if "type_f1" in out and "type_f1_mismatched" in out:
        out["type_f1_gap"] = out["type_f1"] - out["type_f1_mismatched"]
    return out


def bootstrap(stats: dict[str, ClipStats], gt: ClipStats, n_boot: int, seed: int,
              pairs: list[tuple[str, str]]) -> tuple[dict, list[dict]]:
    """({"point": {system: {measure: value}}, "ci95": {system: {measure: [lo, hi]}}}, comparisons): the values on
    all clips (point_values), 95 % percentile intervals over n_boot paired draws of clips (none when 0),
    and for each (a, b) in pairs and each measure, diff = a - b on all clips with its interval; `better` names the
    system whose side of 0 the whole interval lies on (LOWER_IS_BETTER, HIGHER_IS_BETTER), else "neither"."""
    from threadpoolctl import threadpool_limits

    # thousands of small covariances and eigenvalue problems: one BLAS thread each is ~30x faster than
    # threads fighting over 2 busy cores (measured: 1.5 s against 50 s for 200 draws)
    with threadpool_limits(1):
        return _bootstrap(stats, gt, n_boot, seed, pairs)


def point_values(stats: dict[str, ClipStats], gt: ClipStats, seed: int) -> dict[str, dict]:
    """Every system's measures on all the clips (the values the intervals are about)."""
    every = np.arange(len(gt.accel))
    truth = gaussians(gt, every, np.random.default_rng(seed))
    return {s: measures(st, gt, every, np.random.default_rng(seed + 1), gt_gaussians=truth)
            for s, st in stats.items()}


def _bootstrap(stats, gt, n_boot, seed, pairs):
    n = len(gt.accel)
    rng = np.random.default_rng(seed)
    full = point_values(stats, gt, seed)
    if not n_boot:  # the point values alone: no interval, nothing decided
        return {"point": full, "ci95": {}}, []
    draws: dict[str, list[dict]] = {s: [] for s in stats}
    for _ in range(n_boot):
        idx = rng.integers(0, n, n)
        sub = np.random.default_rng(int(rng.integers(0, 2 ** 31)))
        truth = gaussians(gt, idx, sub)  # one truth draw serves every system of this draw
        for s, st in stats.items():
            draws[s].append(measures(st, gt, idx, sub, gt_gaussians=truth))
    ci = {s: {k: [float(np.nanpercentile([d[k] for d in draws[s]], 2.5)),
                  float(np.nanpercentile([d[k] for d in draws[s]], 97.5))] for k in full[s]} for s in stats}
    comparisons = []
    for a, b in pairs:
        if a not in stats or b not in stats:
            continue
        for k in full[a]:
            if k not in full[b] or k not in LOWER_IS_BETTER + HIGHER_IS_BETTER:
                continue
            diffs = np.array([da[k] - db[k] for da, db in zip(draws[a], draws[b])])
            if not np.isfinite(diffs).any():
                continue
            lo, hi = float(np.nanpercentile(diffs, 2.5)), float(np.nanpercentile(diffs, 97.5))
            if k in HIGHER_IS_BETTER:
                better = a if lo > 0 else b if hi < 0 else "neither"
            else:
                better = a if hi < 0 else b if lo > 0 else "neither"
            comparisons.append({"a": a, "b": b, "measure": k, "diff": float(full[a][k] - full[b][k]),
                                "ci95": [lo, hi], "better": better})
    return {"point": full, "ci95": ci}, comparisons
