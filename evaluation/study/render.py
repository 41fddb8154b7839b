"""Study stimuli: every system's motion drawn on one body, from one camera, so that nothing but the motion differs.

The figure is the canonical upper body retargeted to one set of bone lengths (the generator's `retarget`), with
the head and face turned to a neutral direction (straight ahead of the torso: a head turn in the ground truth or
a fixed head in a generator must not tell the systems apart). Limbs are shaded capsules (a cylinder's light
across their width, brighter and thicker when nearer the camera: weak perspective), drawn far to near; the
torso is a filled, shaded quad; the head a shaded sphere with a faint face mark. The camera and its framing
are fixed for a whole study (pelvis at a fixed point of the picture), never fitted to one motion.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from tgt_dataset.skeletons import CANONICAL
from tgt_dataset.timeseries import fill_gaps

J = {n: i for i, n in enumerate(CANONICAL.joint_names)}

# The study figure's bone lengths in metres (an adult upper body); index = child joint, as retarget() takes them.
FIGURE_BONES = {"spine": 0.25, "neck": 0.27, "head": 0.13, "nose": 0.10, "l_shoulder": 0.19, "r_shoulder": 0.19,
                "l_elbow": 0.29, "r_elbow": 0.29, "l_wrist": 0.26, "r_wrist": 0.26, "l_hip": 0.11, "r_hip": 0.11}


def figure_bone_lengths() -> np.ndarray:
    out = np.zeros(CANONICAL.n_joints)
    for name, length in FIGURE_BONES.items():
        out[J[name]] = length
    return out


def _unit(v: np.ndarray) -> np.ndarray:
    n = np.linalg.norm(v, axis=-1, keepdims=True)
    return np.where(n > 1e-9, v / np.maximum(n, 1e-9), 0.0)


def on_figure(motion: np.ndarray) -> np.ndarray:
    """(T, 13, 3) canonical motion -> the same motion on the study figure: bone directions kept, the figure's
    bone lengths, pelvis at the origin, the head upright over the neck and the face straight ahead of the torso."""
    from library_build.generate import retarget

    m = np.asarray(motion, np.float64)
    # a figure cannot have holes: a missing value is interpolated in time (held at the ends), one never seen is 0
    m = fill_gaps(m, missing=~np.isfinite(m))[0]
    m[~np.isfinite(m)] = 0.0
    out = retarget(m, figure_bone_lengths())
    # neutral head: "up" is the spine's direction, "forward" is perpendicular to the shoulder line and up
    up = _unit(out[:, J["neck"]] - out[:, J["pelvis"]])
    across = out[:, J["l_shoulder"]] - out[:, J["r_shoulder"]]  # towards the speaker's left (+x)
    fwd = _unit(np.cross(across, up))
    flip = fwd[:, 2:3] < 0  # forward is +z (towards the camera) for a speaker facing it
    fwd = np.where(flip & (np.abs(fwd[:, 2:3]) > 0.2), -fwd, fwd)
    out[:, J["head"]] = out[:, J["neck"]] + up * FIGURE_BONES["head"]
    out[:, J["nose"]] = out[:, J["neck"]] + _unit(up * 0.35 + fwd) * FIGURE_BONES["nose"] + up * 0.05
    return out


def fit_frames(motion: np.ndarray, n: int) -> np.ndarray:
    """Exactly n frames: cut at n, or hold the last pose (every stimulus of a page lasts as long as its speech)."""
    m = np.asarray(motion)
    if len(m) >= n:
        return m[:n]
    return np.concatenate([m, np.repeat(m[-1:], n - len(m), axis=0)])


@dataclass(frozen=True)
class Camera:
    """A fixed front camera, slightly above the chest, looking at the speaker (weak perspective)."""

    size: int = 360  # square picture, pixels
    view_height_m: float = 1.3  # metres of the scene the picture's height shows
    centre_y_m: float = 0.40  # scene height (above the pelvis) at the picture's centre
    distance_m: float = 3.0  # camera to pelvis, for the perspective scale of near and far parts
    elevation_deg: float = 8.0  # looking slightly down

    def project(self, p: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(..., 3) metres -> pixel (..., 2), depth (..., ) towards the camera, perspective scale (..., )."""
        e = np.deg2rad(self.elevation_deg)
        x, y, z = p[..., 0], p[..., 1] - self.centre_y_m, p[..., 2]
        yc = y * np.cos(e) + z * np.sin(e)
        zc = -y * np.sin(e) + z * np.cos(e)
        s = self.distance_m / np.maximum(self.distance_m - zc, 0.5)
        px = self.size / self.view_height_m
        # the camera faces the speaker: the speaker's left (+x) is the viewer's right
        u = self.size / 2 + px * s * x
        v = self.size / 2 - px * s * yc
        return np.stack([u, v], axis=-1), zc, s


FIGURE_BGR = np.array([176, 132, 92], float)  # one muted blue-grey for every system (BGR)
SKIN_BGR = np.array([178, 204, 236], float)
BACKGROUND = ((236, 233, 229), (200, 196, 191))  # top and bottom of the backdrop gradient (BGR)
LIMBS = [("l_shoulder", "l_elbow", 0.048), ("l_elbow", "l_wrist", 0.040), ("r_shoulder", "r_elbow", 0.048),
         ("r_elbow", "r_wrist", 0.040), ("neck", "head", 0.045), ("l_hip", "r_hip", 0.07)]


def _backdrop(size: int) -> np.ndarray:
    top, bottom = np.array(BACKGROUND[0], float), np.array(BACKGROUND[1], float)
    t = np.linspace(0, 1, size)[:, None, None]
    return np.broadcast_to((top * (1 - t) + bottom * t), (size, size, 3)).astype(np.uint8).copy()


def _shade(colour: np.ndarray, depth: float, depth_range: tuple[float, float], light: float) -> tuple:
    lo, hi = depth_range
    near = 0.5 if hi - lo < 1e-6 else float(np.clip((depth - lo) / (hi - lo), 0, 1))
    c = colour * (0.74 + 0.26 * near) * light
    return tuple(int(v) for v in np.clip(c, 0, 255))


def _capsule(img, a, b, radius_px: float, colour: np.ndarray, depth: float, depth_range, passes: int = 5) -> None:
    """A cylinder lit from the upper left: concentric strokes from a dark rim to a bright core."""
    import cv2

    pa, pb = tuple(int(round(v)) for v in a), tuple(int(round(v)) for v in b)
    for k in range(passes):
        f = 1.0 - k / passes  # 1 (rim) .. 1/passes (core)
        light = 0.70 + 0.45 * (1 - f)
        thick = max(1, int(round(2 * radius_px * f)))
        off = (-0.25 * radius_px * (1 - f), -0.25 * radius_px * (1 - f))  # the highlight sits towards the light
        qa = (int(round(pa[0] + off[0])), int(round(pa[1] + off[1])))
        qb = (int(round(pb[0] + off[0])), int(round(pb[1] + off[1])))
        cv2.line(img, qa if k else pa, qb if k else pb, _shade(colour, depth, depth_range, light), thick, cv2.LINE_AA)


def _sphere(img, c, radius_px: float, colour: np.ndarray, depth: float, depth_range, passes: int = 6) -> None:
    import cv2

    for k in range(passes):
        f = 1.0 - k / passes
        light = 0.80 + 0.4 * (1 - f)
        r = max(1, int(round(radius_px * f)))
        off = 0.35 * radius_px * (1 - f)
        cv2.circle(img, (int(round(c[0] - off)), int(round(c[1] - off))), r,
                   _shade(colour, depth, depth_range, light), -1, cv2.LINE_AA)


def render_body_frames(positions: np.ndarray, camera: Camera = Camera(), overlay: str = "",
                       overlay_from: float = 0.0) -> np.ndarray:
    """(T, 13, 3) motion already on the figure (on_figure) -> (T, S, S, 3) uint8 BGR frames.

    overlay: a line of text written on the frames from fraction `overlay_from` of the clip on (attention checks
    that ask for a given answer: only a viewer who watches sees it)."""
    import cv2

    p = np.asarray(positions, np.float64)
    uv, depth, scale = camera.project(p)
    size = camera.size
    px_per_m = size / camera.view_height_m
    base = _backdrop(size)
    dr = (float(np.min(depth)), float(np.max(depth)))
    frames = np.empty((len(p), size, size, 3), np.uint8)
    start_overlay = int(round(overlay_from * len(p)))
    for f in range(len(p)):
        img = base.copy()
        q, d, s = uv[f], depth[f], scale[f]
        parts = []  # (depth, kind, args)
        for a, b, r in LIMBS:
            ia, ib = J[a], J[b]
            parts.append(((d[ia] + d[ib]) / 2, "limb", (q[ia], q[ib], r * px_per_m * (s[ia] + s[ib]) / 2)))
        torso = [J["l_shoulder"], J["r_shoulder"], J["r_hip"], J["l_hip"]]
        parts.append((float(np.mean(d[torso])) - 0.05, "torso", torso))
        for hand in ("l_wrist", "r_wrist"):
            parts.append((d[J[hand]] + 0.01, "hand", (q[J[hand]], 0.05 * px_per_m * s[J[hand]])))
        parts.append((d[J["head"]] + 0.05, "head", None))  # over the neck
        for depth_k, kind, args in sorted(parts, key=lambda t: t[0]):
            if kind == "limb":
                _capsule(img, args[0], args[1], args[2], FIGURE_BGR, depth_k, dr)
            elif kind == "hand":
                _sphere(img, args[0], args[1], SKIN_BGR, depth_k, dr, passes=4)
            elif kind == "torso":
                poly = np.round(q[args]).astype(np.int32)
                cv2.fillConvexPoly(img, poly, _shade(FIGURE_BGR, depth_k, dr, 0.92), cv2.LINE_AA)
                mid = np.round(np.mean(q[args], axis=0)).astype(np.int32)
                inner = np.round(mid + 0.6 * (q[args] - mid)).astype(np.int32)
                cv2.fillConvexPoly(img, inner, _shade(FIGURE_BGR, depth_k, dr, 1.04), cv2.LINE_AA)
                for i in range(2):  # shoulder caps, so the arms join the torso round
                    sh = q[args[i]]
                    _sphere(img, sh, 0.055 * px_per_m * s[args[i]], FIGURE_BGR, depth_k + 0.02, dr, passes=4)
            else:
                h, n = J["head"], J["nose"]
                r_head = 0.105 * px_per_m * s[h]
                centre = q[h] + 0.35 * (q[h] - q[J["neck"]])
                _sphere(img, centre, r_head, SKIN_BGR, d[h], dr)
                face = centre + 0.45 * (q[n] - q[h])  # a faint, expressionless mouth in the neutral face direction
                y = int(round(face[1] + 0.3 * r_head))
                cv2.line(img, (int(round(face[0] - 0.25 * r_head)), y), (int(round(face[0] + 0.25 * r_head)), y),
                         _shade(SKIN_BGR, d[h], dr, 0.8), max(1, int(r_head / 12)), cv2.LINE_AA)
        if overlay and f >= start_overlay:
            _overlay(img, overlay)
        frames[f] = img
    return frames


def _overlay(img: np.ndarray, text: str) -> None:
    import cv2

    size = img.shape[0]
    words, lines, cur = text.split(), [], ""
    for w in words:  # wrap to the picture's width
        cand = f"{cur} {w}".strip()
        if cv2.getTextSize(cand, cv2.FONT_HERSHEY_SIMPLEX, size / 720, 1)[0][0] > 0.9 * size and cur:
            lines.append(cur)
            cur = w
        else:
            cur = cand
    lines.append(cur)
    scale = size / 720
    thick = max(1, int(round(size / 240)))
    line_h = int(34 * scale) + 4
    y0 = int(0.12 * size)
    cv2.rectangle(img, (0, y0 - line_h), (size, y0 + line_h * (len(lines) - 1) + line_h // 2), (30, 30, 30), -1)
    for k, ln in enumerate(lines):
        cv2.putText(img, ln, (int(0.05 * size), y0 + k * line_h), cv2.FONT_HERSHEY_SIMPLEX, scale,
                    (255, 255, 255), thick, cv2.LINE_AA)


def write_stimulus(path, motion: np.ndarray, fps: float, n_frames: int, wav=None, camera: Camera = Camera(),
                   overlay: str = "", overlay_from: float = 0.0):
    """One stimulus video: the motion on the figure, fitted to n_frames, with the speech when given."""
    from tgt_dataset.export.video import write_frames_video

    frames = render_body_frames(fit_frames(on_figure(motion), n_frames), camera, overlay, overlay_from)
    return write_frames_video(path, frames, fps, wav=wav)
