"""Drawing the robot figure (robot_figure.py) with the study's camera and shading (render.py): rigid links, not
a body. A base and a torso box, a boxy head with a blue hood and two eyes, grey servo discs at the shoulders and
elbows, straight flat-ended links for the upper arms and forearms, paddle hands. Parts are drawn far to near and
are brighter when nearer the camera, lit from the upper left, as the avatar's."""

from __future__ import annotations

import numpy as np

from .render import Camera, _backdrop, _overlay, _shade, _sphere
from .robot_figure import BODY, J, RobotBody

SHELL_BGR = np.array([214, 222, 224], float)  # the gestureBot's off-white shell (a shade darker on the backdrop)
HOOD_BGR = np.array([201, 168, 110], float)  # its blue hood
SERVO_BGR = np.array([88, 88, 88], float)  # its dark grey servos
EYE_BGR = (40, 40, 40)
EDGE = 0.55  # outlines: the part's colour this much darker


def _box_corners(centre, half) -> np.ndarray:
    cx, cy, cz = centre
    hx, hy, hz = half
    return np.array([[cx + sx * hx, cy + sy * hy, cz + sz * hz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)])


# the faces a front camera looking slightly down sees: the front (+z) and the top (+y); corner indices as above
_FRONT = [1, 3, 7, 5]
_TOP = [2, 3, 7, 6]


def _poly(img, pts, colour, depth, dr, light, edge=True):
    import cv2

    poly = np.round(pts).astype(np.int32)
    cv2.fillConvexPoly(img, poly, _shade(colour, depth, dr, light), cv2.LINE_AA)
    if edge:
        cv2.polylines(img, [poly], True, _shade(colour, depth, dr, light * EDGE), 1, cv2.LINE_AA)


def _box(img, camera, centre, half, colour, dr, inset=None):
    """A box seen from the front camera: its top (lighter) and front faces, outlined; `inset`: a panel of
    another colour on the front face, (colour, fraction of the face)."""
    uv, d, _ = camera.project(_box_corners(centre, half))
    _poly(img, uv[_TOP], colour, float(np.mean(d[_TOP])), dr, 1.08)
    _poly(img, uv[_FRONT], colour, float(np.mean(d[_FRONT])), dr, 0.95)
    if inset is not None:
        c2, frac = inset
        q = uv[_FRONT]
        mid = q.mean(0)
        _poly(img, mid + frac * (q - mid), c2, float(np.mean(d[_FRONT])), dr, 1.0, edge=False)


def _link(img, a, b, half_px: float, colour, depth, dr):
    """A straight rigid link: a flat-ended bar, darker edges, a highlight strip towards the light."""
    a, b = np.asarray(a, float), np.asarray(b, float)
    v = b - a
    n = np.linalg.norm(v)
    if n < 1e-6:
        return
    perp = np.array([-v[1], v[0]]) / n
    if perp[0] + perp[1] > 0:  # the highlight sits towards the upper left
        perp = -perp
    for frac, light, edge in ((1.0, 0.85, True), (0.7, 1.0, False), (0.3, 1.15, False)):
        off = perp * half_px * (1.0 - frac) * 0.6
        w = perp * half_px * frac
        _poly(img, np.array([a + w + off, b + w + off, b - w + off, a - w + off]), colour, depth, dr, light, edge)


def render_robot_frames(joints: np.ndarray, hands: np.ndarray, camera: Camera = Camera(), overlay: str = "",
                        overlay_from: float = 0.0, body: RobotBody = BODY) -> np.ndarray:
    """(T, 13, 3) robot joints and (T, 2, 3) hand tips (robot_figure.forward_kinematics) -> (T, S, S, 3) uint8
    BGR frames (the overlay as render.render_body_frames')."""
    import cv2

    p = np.asarray(joints, np.float64)
    h = np.asarray(hands, np.float64)
    uv, depth, scale = camera.project(p)
    huv, hdepth, hscale = camera.project(h)
    size = camera.size
    px_per_m = size / camera.view_height_m
    base_img = _backdrop(size)
    # one depth range for the whole clip (the torso's front to the farthest reach), as the avatar's
    dr = (float(min(depth.min(), hdepth.min(), -body.torso_half[2])), float(max(depth.max(), hdepth.max())))
    frames = np.empty((len(p), size, size, 3), np.uint8)
    start_overlay = int(round(overlay_from * len(p)))
    torso_c = (0.0, body.torso_half[1] / 2, 0.0)
    torso_h = (body.torso_half[0], body.torso_half[1] / 2, body.torso_half[2])
    base_c = (0.0, -body.base_half[1] / 2, 0.0)
    base_h = (body.base_half[0], body.base_half[1] / 2, body.base_half[2])
    head_c = tuple(p[0, J["head"]])
    # the rigid body's parts sit at their centres' depths (an arm behind the torso is drawn before it)
    _, fixed_depth, _ = camera.project(np.array([base_c, torso_c, head_c]))
    for f in range(len(p)):
        img = base_img.copy()
        q, d, s = uv[f], depth[f], scale[f]
        parts = [(fixed_depth[0], "base", None), (fixed_depth[1], "torso", None), (fixed_depth[2], "head", None)]
        for k, (sh, el, wr) in enumerate((("l_shoulder", "l_elbow", "l_wrist"), ("r_shoulder", "r_elbow", "r_wrist"))):
            i, e, w = J[sh], J[el], J[wr]
            parts.append(((d[i] + d[e]) / 2, "link", (q[i], q[e], 0.032 * px_per_m * (s[i] + s[e]) / 2)))
            parts.append(((d[e] + d[w]) / 2, "link", (q[e], q[w], 0.026 * px_per_m * (s[e] + s[w]) / 2)))
            parts.append((d[w] + 0.005, "hand", (q[w], huv[f, k], 0.04 * px_per_m * hscale[f, k])))
            parts.append((d[i] + 0.03, "servo", (q[i], 0.05 * px_per_m * s[i])))
            parts.append((d[e] + 0.01, "servo", (q[e], 0.036 * px_per_m * s[e])))
        for depth_k, kind, args in sorted(parts, key=lambda t: t[0]):
            if kind == "base":
                _box(img, camera, base_c, base_h, SERVO_BGR * 1.3, dr)
            elif kind == "torso":
                _box(img, camera, torso_c, torso_h, SHELL_BGR, dr, inset=(HOOD_BGR, 0.55))
            elif kind == "head":
                neck_a, _, _ = camera.project(np.array([[0, body.torso_half[1], 0],
                                                        [0, body.torso_half[1] + body.neck + 0.02, 0]]))
                _link(img, neck_a[0], neck_a[1], 0.03 * px_per_m, SERVO_BGR, 0.0, dr)
                _box(img, camera, head_c, body.head_half, SHELL_BGR, dr)
                hood = (head_c[0], head_c[1] + body.head_half[1] * 0.75, head_c[2])
                _box(img, camera, hood, (body.head_half[0] * 1.04, body.head_half[1] * 0.3, body.head_half[2] * 1.04),
                     HOOD_BGR, dr)
                eyes, _, es = camera.project(np.array([[sx * 0.045, head_c[1] - 0.01, head_c[2] + body.head_half[2]]
                                                       for sx in (-1, 1)]))
                for e_uv, e_s in zip(eyes, es):
                    cv2.circle(img, tuple(int(round(v)) for v in e_uv), max(1, int(round(0.018 * px_per_m * e_s))),
                               EYE_BGR, -1, cv2.LINE_AA)
            elif kind == "link":
                _link(img, args[0], args[1], args[2], SHELL_BGR, depth_k, dr)
            elif kind == "hand":
                _link(img, args[0], args[1], args[2], SHELL_BGR * 0.93, depth_k, dr)
            else:
                _sphere(img, args[0], args[1], SERVO_BGR, depth_k, dr, passes=3)
        if overlay and f >= start_overlay:
            _overlay(img, overlay)
        frames[f] = img
    return frames


def write_robot_stimulus(path, motion: np.ndarray, fps: float, wav=None, camera: Camera = Camera(),
                         overlay: str = "", overlay_from: float = 0.0) -> np.ndarray:
    """One stimulus video of a motion already on the study figure (render.on_figure, fitted to its length) as
    the robot plays it; -> the robot's (T, 13, 3) joints (what the viewer sees)."""
    from tgt_dataset.export.video import write_frames_video

    from .robot_figure import robot_motion

    rm = robot_motion(motion, fps)
    write_frames_video(path, render_robot_frames(rm.joints, rm.hands, camera, overlay, overlay_from), fps, wav=wav)
    return rm.joints
