"""The 3D motion form of every imagistic concept: a stroke path for one or both wrists.

Coordinates are the speaker's gesture space, metres, relative to the chest point (on the torso axis, 0.12 m
below the neck) in the torso frame: `out` is lateral towards the moving hand's own side (so one symmetric
path serves both hands), `y` up, `z` forward. Paths are scaled by the speaker's size and amplitude when they
are played (motion.py). `hands`:
  both       both wrists follow the path, mirrored;
  dominant   the dominant hand (the speaker's handedness), the other rests;
  left/right that hand (directions are the speaker's own left and right).
`dur` is the stroke's base duration in seconds (scaled by the speaker's tempo and jittered).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .lexicon import CONCEPTS


@dataclass(frozen=True)
class Form:
    hands: str
    path: tuple[tuple[float, float, float], ...]  # waypoints (out, y, z), passed through in order
    dur: float


def _circle(cx, cy, cz, r, plane="xy", loops=1.0, start=90.0, n=9):
    out = []
    for k in range(int(round((n - 1) * loops)) + 1):
        a = np.radians(start + 360.0 * k / (n - 1))
        if plane == "xy":
            out.append((cx + r * np.cos(a), cy + r * np.sin(a), cz))
        else:  # horizontal (transverse) plane
            out.append((cx + r * np.cos(a), cy, cz + r * np.sin(a)))
    return tuple((round(float(x), 4), round(float(y), 4), round(float(z), 4)) for x, y, z in out)


FORMS: dict[str, Form] = {
    "big": Form("both", ((0.10, 0.0, 0.30), (0.42, 0.08, 0.25)), 0.6),
    "small": Form("both", ((0.16, 0.02, 0.32), (0.035, 0.03, 0.34)), 0.5),
    "high": Form("dominant", ((0.15, 0.10, 0.30), (0.22, 0.45, 0.22)), 0.6),
    "low": Form("dominant", ((0.15, 0.0, 0.35), (0.18, -0.25, 0.30)), 0.5),
    "long": Form("both", ((0.06, -0.05, 0.32), (0.46, -0.05, 0.28)), 0.8),
    "many": Form("both", ((0.08, 0.0, 0.35), (0.25, 0.06, 0.38), (0.42, 0.0, 0.25)), 0.8),
    "flat": Form("dominant", ((0.0, -0.02, 0.36), (0.38, -0.02, 0.30)), 0.6),
    "circle": Form("dominant", _circle(0.12, 0.05, 0.35, 0.13), 0.9),
    "wall": Form("both", ((0.22, 0.25, 0.32), (0.24, -0.10, 0.34)), 0.6),
    "box": Form("both", ((0.05, 0.18, 0.30), (0.22, 0.18, 0.30), (0.22, -0.05, 0.32)), 0.8),
    "ball": Form("both", ((0.13, 0.12, 0.33), (0.17, 0.0, 0.38), (0.13, -0.10, 0.33)), 0.7),
    "line": Form("dominant", ((-0.05, 0.05, 0.35), (0.38, 0.05, 0.35)), 0.6),
    "wave": Form("dominant", ((-0.05, 0.0, 0.34), (0.05, 0.06, 0.35), (0.15, 0.0, 0.35), (0.25, 0.06, 0.34),
                              (0.35, 0.0, 0.32)), 0.9),
    "bridge": Form("dominant", ((-0.05, 0.0, 0.30), (0.15, 0.15, 0.38), (0.35, 0.0, 0.30)), 0.8),
    "explode": Form("both", ((0.04, 0.02, 0.30), (0.40, 0.22, 0.30)), 0.35),
    "grow": Form("both", ((0.08, -0.05, 0.30), (0.30, 0.15, 0.30)), 1.0),
    "shrink": Form("both", ((0.32, 0.12, 0.30), (0.08, 0.0, 0.32)), 0.9),
    "rise": Form("both", ((0.14, -0.10, 0.32), (0.16, 0.30, 0.30)), 0.8),
    "fall": Form("both", ((0.16, 0.30, 0.30), (0.16, -0.15, 0.32)), 0.6),
    "spin": Form("dominant", _circle(0.10, 0.05, 0.35, 0.08, loops=1.5), 1.0),
    "separate": Form("both", ((0.03, 0.05, 0.35), (0.30, 0.05, 0.32)), 0.45),
    "connect": Form("both", ((0.30, 0.05, 0.30), (0.03, 0.05, 0.36)), 0.6),
    "push": Form("both", ((0.14, 0.12, 0.15), (0.15, 0.12, 0.45)), 0.45),
    "pull": Form("both", ((0.14, 0.10, 0.45), (0.16, 0.08, 0.12)), 0.5),
    "cut": Form("dominant", ((0.10, 0.25, 0.32), (0.10, -0.12, 0.38)), 0.3),
    "open": Form("both", ((0.05, 0.0, 0.32), (0.30, -0.02, 0.36)), 0.6),
    "close": Form("both", ((0.28, 0.05, 0.33), (0.05, 0.05, 0.30)), 0.5),
    "hold": Form("dominant", ((0.12, 0.0, 0.28), (0.12, 0.05, 0.42)), 0.4),
    "give": Form("dominant", ((0.08, -0.02, 0.25), (0.22, 0.0, 0.48)), 0.6),
    "up": Form("dominant", ((0.14, -0.05, 0.30), (0.16, 0.42, 0.28)), 0.55),
    "down": Form("dominant", ((0.14, 0.20, 0.30), (0.14, -0.20, 0.35)), 0.5),
    "left": Form("left", ((0.12, 0.05, 0.30), (0.50, 0.15, 0.22)), 0.55),
    "right": Form("right", ((0.12, 0.05, 0.30), (0.50, 0.15, 0.22)), 0.55),
    "forward": Form("dominant", ((0.12, 0.10, 0.15), (0.12, 0.10, 0.50)), 0.5),
    "back": Form("dominant", ((0.15, 0.05, 0.30), (0.30, 0.28, 0.10)), 0.6),
    "around": Form("dominant", _circle(0.12, 0.0, 0.30, 0.14, plane="xz", start=-90.0), 1.0),
    "together": Form("both", ((0.35, 0.0, 0.30), (0.05, 0.02, 0.34)), 0.6),
    "apart": Form("both", ((0.05, 0.0, 0.34), (0.38, 0.0, 0.30)), 0.6),
    "self": Form("dominant", ((0.15, -0.05, 0.30), (-0.02, 0.05, 0.13)), 0.5),
}

missing = sorted(c.name for c in CONCEPTS if c.name not in FORMS)
if missing:  # pragma: no cover - a lexicon edit without its form
    raise RuntimeError(f"concepts without a motion form: {missing}")
