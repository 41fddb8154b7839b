"""How the motion of a libraries' corpus moves, kept in the libraries' manifest (`motion_stats`), so that
`tgt generate` can say how its output compares (issue 28: real speech in, its jerk, acceleration and speed
distribution against the truth statistics of the libraries' corpus). Pure numpy: tgt_dataset/motion/
kinematics.py, the measures `tgt eval motion` uses."""

from __future__ import annotations

import numpy as np

from tgt_dataset.motion import kinematics as M


def corpus_motion_stats(motions: list[np.ndarray], fps: float) -> dict:
    """Mean acceleration and jerk over the clips (each clip's own mean, as `tgt eval motion` averages them) and
    the pooled joint-speed histogram of every gesture clip the libraries were cut from (before screening)."""
    ms = [np.asarray(m, np.float64) for m in motions if len(m) >= 4]
    if not ms:
        return {}
    accel = [M.average_acceleration(m, fps) for m in ms]
    jerk = [M.average_jerk(m, fps) for m in ms]
    return {"clips": len(ms), "fps": float(fps), "acceleration": float(np.nanmean(accel)),
            "jerk": float(np.nanmean(jerk)), "speed_bins": M.SPEED_BINS.tolist(),
            "speed_histogram": M.speed_histogram(np.concatenate(ms), fps).tolist()}


def compare(motion: np.ndarray, fps: float, stats: dict) -> dict:
    """The generated motion's acceleration, jerk and speed histogram against the corpus statistics."""
    m = np.asarray(motion, np.float64)
    if abs(float(stats.get("fps", fps)) - fps) > 1e-6:
        from tgt_dataset.timeseries import resample_rate

        m = resample_rate(m, fps, float(stats["fps"]))
        fps = float(stats["fps"])
    a, j = M.average_acceleration(m, fps), M.average_jerk(m, fps)
    h = M.hellinger(M.speed_histogram(m, fps, np.asarray(stats["speed_bins"])), np.asarray(stats["speed_histogram"]))
    return {"acceleration": a, "acceleration_ratio": a / stats["acceleration"] if stats["acceleration"] else None,
            "jerk": j, "jerk_ratio": j / stats["jerk"] if stats["jerk"] else None, "speed_hellinger": h,
            "corpus": {k: stats[k] for k in ("clips", "acceleration", "jerk")}}


def line(c: dict) -> str:
    k = c["corpus"]
    return (f"motion against the libraries' corpus ({k['clips']} gesture clips): acceleration {c['acceleration']:.2f} "
            f"m/s² ({c['acceleration_ratio']:.2f}x its {k['acceleration']:.2f}), jerk {c['jerk']:.1f} m/s³ "
            f"({c['jerk_ratio']:.2f}x its {k['jerk']:.1f}), speed-distribution Hellinger {c['speed_hellinger']:.3f}")
