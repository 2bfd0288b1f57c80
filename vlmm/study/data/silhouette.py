"""Data set 1: a 2-D figure exercising, rendered to video (Section 2.1.1, Figure 1).

An articulated figure seen from the front (head, neck, torso, upper and lower
arms, thighs, shins, feet) whose pose follows the routine of Figure 1(b):
exercise A (sideways arm raise) four times, the sub-exercise S (side bend left
then right, the other arm over the head) four times, exercise B (squat, feet
planted) four times, and S four times again: 40 s at 25 frames per second.
The test routine repeats each three times. The frames are rendered with
OpenCV onto a textured background with sensor noise, ready for
:mod:`vlmm.study.data.tracking`.
"""
from dataclasses import dataclass, field

import cv2
import numpy as np
from scipy.ndimage import gaussian_filter

from ..._checks import check_int, check_rng
from .routine import Movement, Variation, blocks, timeline

FPS = 25
FRAME = 200  # frames are FRAME x FRAME pixels

# Pose vector: trunk tilt (rad, + leans to image right), left and right
# shoulder abduction (rad from hanging down; "left" is image left), left and
# right elbow flexion (rad), pelvis drop (px), pelvis shift (px).
POSE = ("trunk", "l_shoulder", "r_shoulder", "l_elbow", "r_elbow", "drop", "shift")
NEUTRAL = np.array([0.0, 0.38, 0.38, 0.15, 0.15, 0.0, 0.0])


def _pose(**kw):
    v = np.zeros(len(POSE))
    for k, val in kw.items():
        v[POSE.index(k)] = val
    return v


A = Movement("A", 2.3, extremes=(_pose(l_shoulder=1.4, r_shoulder=1.4, l_elbow=-0.1, r_elbow=-0.1),))
B = Movement("B", 2.5, extremes=(_pose(drop=30.0, l_shoulder=0.5, r_shoulder=0.5,
                                       l_elbow=0.5, r_elbow=0.5),))
S = Movement("S", 2.7, extremes=(_pose(trunk=-0.42, r_shoulder=1.95, r_elbow=0.35, l_shoulder=0.3),
                                 _pose(trunk=0.42, l_shoulder=1.95, l_elbow=0.35, r_shoulder=0.3)))
VARIATION = Variation(tempo=0.10, amplitude=0.08,
                      sway=_pose(trunk=0.02, shift=2.0), sway_seconds=7.0,
                      noise=_pose(trunk=0.012, l_shoulder=0.03, r_shoulder=0.03,
                                  l_elbow=0.03, r_elbow=0.03, drop=0.6))


def routine(repeats):
    """The routine of Figure 1(b): A, S, B, S, each ``repeats`` times."""
    return blocks([(A, repeats), (S, repeats), (B, repeats), (S, repeats)])


@dataclass(frozen=True)
class Body:
    """Segment lengths and thicknesses in pixels, and where the figure stands."""
    pelvis: tuple = (100.0, 112.0)
    trunk: float = 46.0
    neck: float = 7.0
    head: float = 10.5
    shoulder: float = 16.0
    hip: float = 9.0
    upper_arm: float = 27.0
    forearm: float = 25.0
    thigh: float = 36.0
    shin: float = 35.0
    stance: float = 13.0
    widths: dict = field(default_factory=lambda: dict(
        neck=9, upper_arm=9, forearm=7, thigh=14, shin=10, foot=6))


def _rot(v, a):
    c, s = np.cos(a), np.sin(a)
    return np.stack([c * v[..., 0] - s * v[..., 1], s * v[..., 0] + c * v[..., 1]], axis=-1)


def joints(pose, body=Body()):
    """Joint positions (image coordinates, y down) for poses, by forward kinematics.

    Parameters
    ----------
    pose : ndarray, shape (n, 7)
        Pose vectors (:data:`POSE`), neutral included.

    Returns
    -------
    dict of str to ndarray, shape (n, 2)
    """
    trunk, ls, rs, le, re, drop, shift = (pose[:, i] for i in range(7))
    n = pose.shape[0]
    pelvis = np.column_stack([np.full(n, body.pelvis[0]) + shift, np.full(n, body.pelvis[1]) + drop])
    up = np.column_stack([np.sin(trunk), -np.cos(trunk)])  # trunk direction
    side = np.column_stack([np.cos(trunk), np.sin(trunk)])  # towards image right
    neck = pelvis + body.trunk * up
    head = neck + (body.neck + body.head) * up
    out = dict(pelvis=pelvis, neck=neck, head=head)
    for name, sign, abd, elbow in (("l", -1, ls, le), ("r", 1, rs, re)):
        shoulder = neck + sign * body.shoulder * side - 3.0 * up
        down = -up
        # Abduction swings the arm outwards from hanging along the trunk.
        arm_dir = _rot(down, -sign * abd)
        elbow_pt = shoulder + body.upper_arm * arm_dir
        wrist = elbow_pt + body.forearm * _rot(arm_dir, -sign * elbow)
        hip = pelvis + sign * body.hip * np.column_stack([np.ones(n), np.zeros(n)])
        ankle = np.column_stack([np.full(n, body.pelvis[0] + sign * body.stance),
                                 np.full(n, body.pelvis[1] + 0.985 * (body.thigh + body.shin))])
        knee = _knee(hip, ankle, body.thigh, body.shin, sign)
        out.update({f"{name}_shoulder": shoulder, f"{name}_elbow": elbow_pt, f"{name}_wrist": wrist,
                    f"{name}_hip": hip, f"{name}_knee": knee, f"{name}_ankle": ankle})
    return out


def _knee(hip, ankle, l1, l2, sign):
    """Two-link inverse kinematics with the knee bending outwards (feet planted)."""
    d = ankle - hip
    dist = np.clip(np.linalg.norm(d, axis=1), 1e-6, l1 + l2 - 1e-6)
    a = (l1 ** 2 - l2 ** 2 + dist ** 2) / (2 * dist)
    h = np.sqrt(np.maximum(l1 ** 2 - a ** 2, 0.0))
    u = d / dist[:, None]
    perp = np.column_stack([-u[:, 1], u[:, 0]])
    # Bend towards the figure's outside: image left for the left leg.
    perp *= np.where(perp[:, 0] * sign >= 0, 1.0, -1.0)[:, None]
    return hip + a[:, None] * u + h[:, None] * perp


def pixel_joints(j):
    """Joint positions and the torso and feet polygons rounded to whole pixels, every frame at once.

    The same numbers :func:`draw` would round frame by frame, in one pass
    (rounding elementwise does not depend on how the frames are grouped).
    """
    px = {k: np.round(v).astype(int) for k, v in j.items()}
    torso = np.stack([j["l_shoulder"], j["r_shoulder"], j["r_hip"] + [3, 0], j["l_hip"] - [3, 0]], axis=1)
    px["torso"] = np.round(torso).astype(np.int32)
    for s in "lr":
        px[f"{s}_foot"] = np.round(j[f"{s}_ankle"] + [(-7 if s == "l" else 7), 2]).astype(int)
    return px


def draw(px, t, image, value, body=Body()):
    """Draw frame ``t`` of the figure with pixel joints ``px`` (:func:`pixel_joints`) into ``image`` (in place)."""
    w = body.widths
    at = {k: v[t].tolist() for k, v in px.items() if k != "torso"}

    def seg(a, b, width):
        p, q = tuple(at[a]), tuple(at[b])
        cv2.line(image, p, q, value, thickness=width, lineType=cv2.LINE_8)
        for pt in (p, q):
            cv2.circle(image, pt, width // 2, value, -1, cv2.LINE_8)

    cv2.fillConvexPoly(image, px["torso"][t], value, cv2.LINE_8)
    cv2.circle(image, tuple(at["head"]), int(body.head), value, -1, cv2.LINE_8)
    seg("neck", "pelvis", 6)
    seg("neck", "head", w["neck"])
    for s in "lr":
        seg(f"{s}_shoulder", f"{s}_elbow", w["upper_arm"])
        seg(f"{s}_elbow", f"{s}_wrist", w["forearm"])
        seg(f"{s}_hip", f"{s}_knee", w["thigh"])
        seg(f"{s}_knee", f"{s}_ankle", w["shin"])
        cv2.line(image, tuple(at[f"{s}_ankle"]), tuple(at[f"{s}_foot"]), value, w["foot"], cv2.LINE_8)


def render(pose, rng, body=Body(), noise_sd=4.0):
    """Render poses to grey-level video frames and an empty background plate.

    The background is smooth random texture with a vertical gradient; the
    figure is darker, with its own texture; every frame (and the plate) gets
    fresh sensor noise.

    Returns
    -------
    frames : ndarray of uint8, shape (n, FRAME, FRAME)
    background : ndarray of uint8, shape (FRAME, FRAME)
        One empty frame, as a real camera would record before the person enters.
    """
    n = pose.shape[0]
    px = pixel_joints(joints(NEUTRAL + pose, body))
    yy = np.linspace(0, 1, FRAME)[:, None]
    scene = 150 + 25 * yy + 18 * gaussian_filter(rng.standard_normal((FRAME, FRAME)), 3.0) * 3
    cloth = 62 + 10 * gaussian_filter(rng.standard_normal((FRAME, FRAME)), 1.5) * 3
    scene, cloth = scene.astype(np.float32), cloth.astype(np.float32)
    frames = np.empty((n, FRAME, FRAME), dtype=np.uint8)
    mask = np.zeros((FRAME, FRAME), dtype=np.uint8)
    img = np.empty((FRAME, FRAME), dtype=np.float32)
    for t in range(n):
        mask[:] = 0
        draw(px, t, mask, 255, body)
        rng.standard_normal((FRAME, FRAME), dtype=np.float32, out=img)
        img *= noise_sd
        img += np.where(mask > 0, cloth, scene)
        np.rint(img, out=img)
        np.clip(img, 0, 255, out=img)
        frames[t] = img
    noise = rng.standard_normal((FRAME, FRAME), dtype=np.float32)
    plate = np.clip(np.rint(scene + noise_sd * noise), 0, 255)
    return frames, plate.astype(np.uint8)


def make_video(repeats, rng, total_frames=None, variability=1.0):
    """Pose trajectory, labels, repetitions and rendered frames of one routine.

    Parameters
    ----------
    repeats : int
        Repetitions of each exercise and sub-exercise (4 for training, 3 for test).
    rng : numpy.random.Generator or int
    total_frames : int, optional
        Exact length (1000 frames = 40 s for the paper's training routine).
    variability : float
        How variable the performer is, relative to :data:`VARIATION` (0:
        every repetition of a movement identical).

    Returns
    -------
    dict with ``pose`` (n, 7), ``labels`` (n,), ``rep`` (n,), ``frames``
    (n, FRAME, FRAME) and ``background`` (FRAME, FRAME).
    """
    repeats = check_int(repeats, "repeats", minimum=1)
    rng = check_rng(rng)
    pose, labels, rep = timeline(routine(repeats), FPS, len(POSE), VARIATION.scaled(variability), rng,
                                 total_frames)
    frames, background = render(pose, rng)
    return dict(pose=pose, labels=labels, rep=rep, frames=frames, background=background)
