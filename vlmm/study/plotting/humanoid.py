"""Off-screen 3-D rendering of marker data as a humanoid, with pyvista.

Limbs are the bones between markers drawn as tubes, joints as spheres, the
head a sphere at the head marker, standing on a floor disc. The meshes are
built once and only their points move from frame to frame, so animating a
sequence costs one render per frame. Rendering is off-screen through EGL (no
display needed); the same input gives the same pixels.

Two skeletons are drawn: :data:`HUMANOID`, the 13 markers of the synthetic
capture (and of the "acting" recording, whose joints are in their order),
and :data:`GAIT`, the 14 lower-body markers of the "gait" recording
(:data:`vlmm.study.data.datasets.GAIT_MARKERS`: trunk, pelvis and legs, no head or
arms), its left leg red and its right leg blue as in :mod:`vlmm.study.plotting.stick`.
"""
import os

os.environ.setdefault("VTK_DEFAULT_OPENGL_WINDOW", "vtkEGLRenderWindow")

from dataclasses import dataclass  # noqa: E402

import numpy as np  # noqa: E402
import pyvista as pv  # noqa: E402

from ... import _io  # noqa: E402
from ..data.datasets import GAIT_MARKERS  # noqa: E402
from ..data.markers import BONES, MARKERS  # noqa: E402

pv.OFF_SCREEN = True
# Camera in object-centred coordinates (pelvis at the origin, facing +y, z up):
# in front, to the person's left, a little above.
CAMERA = [(1.8, 4.2, 0.9), (0.0, 0.0, -0.1), (0.0, 0.0, 1.0)]
LIMB = "#4a79b0"
JOINT = "#24466e"
HEAD = "#e0b48c"
HEAD_RADIUS = 0.11
LEFT, RIGHT, TRUNK = "#D55E00", "#0072B2", "#555555"  # Okabe-Ito vermillion and blue, as in the stick figures


@dataclass(frozen=True)
class Skeleton:
    """What to draw of a set of markers.

    Attributes
    ----------
    names : tuple of str
        The markers, in the order of the poses' points.
    derived : tuple of (str, tuple of str)
        Extra points, each the mean of the named markers (e.g. the neck
        between the shoulders), appended after the markers.
    parts : tuple of (str, tuple of (str, str))
        Groups of bones drawn in one colour: (colour, bones by point name).
    joints : tuple of str
        Points drawn as spheres.
    head : str or None
        The point a head sphere is drawn at.
    feet : tuple of str
        The floor goes just under the lowest of these.
    camera : list
        pyvista camera position (position, focal point, view up).
    """
    names: tuple
    derived: tuple
    parts: tuple
    joints: tuple
    head: object
    feet: tuple
    camera: list

    def points(self, X):
        """The markers and derived points of one pose X, shape (n_markers, 3)."""
        X = np.asarray(X, float)
        if X.shape != (len(self.names), 3):
            raise ValueError(f"a pose must have shape ({len(self.names)}, 3), got {X.shape}")
        idx = {m: i for i, m in enumerate(self.names)}
        extra = [X[[idx[m] for m in of]].mean(axis=0) for _, of in self.derived]
        return np.vstack([X] + extra) if extra else X

    def index(self, name):
        return (list(self.names) + [d for d, _ in self.derived]).index(name)


#: The synthetic capture's 13 markers; point 13 is the neck (mid-shoulders).
HUMANOID = Skeleton(
    names=tuple(MARKERS), derived=(("neck", ("l_shoulder", "r_shoulder")),),
    parts=((LIMB, tuple((a, b) for a, b in BONES if a != "head") + (("neck", "head"),)),),
    joints=tuple(m for m in MARKERS if m != "head"), head="head", feet=("l_ankle", "r_ankle"), camera=CAMERA)


def _leg(s):
    return ((f"{s}hip", f"{s}LEK"), (f"{s}LEK", f"{s}LM"), (f"{s}LM", f"{s}HEE"), (f"{s}HEE", f"{s}MT2"),
            (f"{s}MT2", f"{s}LM"))


#: The "gait" recording's 14 markers: the trunk from mid-trunk (C7 and the
#: jugular notch) to mid-pelvis, the pelvis as its four iliac spines, each hip
#: (the mean of its two spines) to knee to ankle, the foot as ankle, heel, toe.
#: Seen from in front and to the left, lower than the humanoid's camera.
GAIT = Skeleton(
    names=tuple(GAIT_MARKERS),
    derived=(("trunk", ("C7", "JN")), ("pelvis", ("LASIS", "RASIS", "LPSIS", "RPSIS")),
             ("Lhip", ("LASIS", "LPSIS")), ("Rhip", ("RASIS", "RPSIS"))),
    parts=((TRUNK, (("C7", "JN"), ("trunk", "pelvis"), ("LASIS", "RASIS"), ("RASIS", "RPSIS"),
                    ("RPSIS", "LPSIS"), ("LPSIS", "LASIS"))),
           (RIGHT, _leg("R")), (LEFT, _leg("L"))),
    joints=tuple(GAIT_MARKERS), head=None, feet=("LHEE", "RHEE", "LMT2", "RMT2"),
    camera=[(-2.9, 2.35, 0.45), (0.0, 0.0, -0.3), (0.0, 0.0, 1.0)])


class _Scene:
    """A plotter holding one figure whose pose can be changed in place."""

    def __init__(self, window_size, skeleton=HUMANOID):
        self.skeleton = s = skeleton
        self.plotter = pv.Plotter(off_screen=True, window_size=list(window_size))
        self.plotter.set_background("white")
        n_points = len(s.names) + len(s.derived)
        self.bones = [pv.PolyData(np.zeros((n_points, 3)), lines=np.hstack([[2, s.index(a), s.index(b)]
                                                                            for a, b in bones]))
                      for _, bones in s.parts]
        self._joints = [s.index(m) for m in s.joints]
        self.joints = pv.PolyData(np.zeros((len(self._joints), 3)))
        self.head_template = pv.Sphere(radius=HEAD_RADIUS, theta_resolution=24, phi_resolution=16)
        self.head = self.head_template.copy()
        self.floor_template = pv.Disc(center=(0, 0, 0), inner=0, outer=0.6, normal=(0, 0, 1), c_res=48)
        self.floor = self.floor_template.copy()
        p = self.plotter
        p.add_mesh(self.floor, color="#e6e6e6")
        for (colour, _), mesh in zip(s.parts, self.bones):
            p.add_mesh(mesh, color=colour, line_width=9, render_lines_as_tubes=True)
        p.add_mesh(self.joints, color=JOINT, point_size=13, render_points_as_spheres=True)
        if s.head is not None:
            p.add_mesh(self.head, color=HEAD, smooth_shading=True)
        p.camera_position = s.camera
        p.camera.view_angle = 26.0

    def pose(self, X, render=True):
        """Move the figure to pose X and render it (``render=False``: leave that to the caller, as
        ``write_frame`` renders the frame it writes)."""
        s = self.skeleton
        P = s.points(X)
        for mesh in self.bones:
            mesh.points = P
        self.joints.points = P[self._joints]
        if s.head is not None:
            self.head.points = self.head_template.points + P[s.index(s.head)]
        # Object-centred data put the pelvis at the origin: the floor goes under the feet.
        floor = float(P[[s.index(m) for m in s.feet], 2].min()) - 0.07
        self.floor.points = self.floor_template.points + np.array([0.0, 0.0, floor])
        if render:
            self.plotter.render()


def render(poses, window_size=(260, 340), skeleton=HUMANOID):
    """Render each pose to an RGB image with the same camera.

    Parameters
    ----------
    poses : sequence of ndarray, shape (n_markers, 3)
        Markers in the order of ``skeleton.names`` (for :data:`HUMANOID`,
        :data:`vlmm.study.data.markers.MARKERS`), metres, object-centred.
    window_size : (int, int)
    skeleton : Skeleton
        :data:`HUMANOID` or :data:`GAIT`.

    Returns
    -------
    list of ndarray of uint8, shape (h, w, 3)
    """
    scene = _Scene(window_size, skeleton)
    images = []
    for X in poses:
        scene.pose(X)
        images.append(scene.plotter.screenshot(return_img=True))
    scene.plotter.close()
    return images


def animate(poses, path, fps=25, window_size=(260, 340), skeleton=HUMANOID):
    """Write an animated GIF of a pose sequence (atomically) and return its path.

    Parameters as for :func:`render`; ``fps`` is the GIF's frame rate.
    """
    with _io.atomic_path(path) as tmp:
        scene = _Scene(window_size, skeleton)
        scene.plotter.open_gif(str(tmp), fps=fps)
        for X in poses:
            # write_frame renders the frame itself: a second render of the same scene gave the same GIF, bit for
            # bit, in twice the time.
            scene.pose(X, render=False)
            scene.plotter.write_frame()
        scene.plotter.close()
    return path


def synthesis_strips(X_gait, X_acting, fps_gait, fps_acting, source="the prototype VLMM"):
    """Synthesised gait and acting on one figure (notebook 11): side-view sticks and rendered humanoids.

    (a) The whole gait sequence every 0.1 s as stick figures
    (:func:`vlmm.study.plotting.stick.gait_strip`), (b) its first second rendered
    every 0.1 s with :data:`GAIT`, (c) the acting sequence rendered every
    second with :data:`HUMANOID`.

    Parameters
    ----------
    X_gait : ndarray, shape (n_frames, 14, 3)
        Gait markers in the order of :data:`vlmm.study.data.datasets.GAIT_MARKERS`,
        object-centred metres (:func:`vlmm.motion.from_configuration`).
    X_acting : ndarray, shape (n_frames, 13, 3)
        Acting joints in the order of :data:`vlmm.study.data.markers.MARKERS`.
    fps_gait, fps_acting : int
        Frame rates (0.1 s of gait is ``fps_gait // 10`` frames).
    source : str
        What synthesised them, for the titles.

    Returns
    -------
    matplotlib Figure
    """
    import matplotlib.pyplot as plt

    from .figures import humanoid_strip
    from .stick import gait_strip

    tenth = max(fps_gait // 10, 1)
    shown_gait, shown = np.arange(0, min(fps_gait, len(X_gait)), tenth), np.arange(0, len(X_acting), fps_acting)
    gait_images = render(X_gait[shown_gait], window_size=(150, 210), skeleton=GAIT)
    images = render(X_acting[shown], window_size=(150, 210))
    fig, axes = plt.subplots(3, 1, figsize=(11, 7.8), gridspec_kw=dict(height_ratios=[0.75, 1.1, 1.1]))
    gait_strip(axes[0], X_gait, every=tenth,
               title=f"(a) gait: {len(X_gait) / fps_gait:.0f} s synthesised by {source}, every 0.1 s "
               "(left leg red and solid, right leg blue and dashed)")
    humanoid_strip(gait_images, axes[1], labels=[f"{f / fps_gait:.1f} s" for f in shown_gait])
    axes[1].set_title("(b) gait: its first second rendered, every 0.1 s", fontsize=10)
    humanoid_strip(images, axes[2], labels=[f"{f / fps_acting:.0f} s" for f in shown])
    axes[2].set_title(f"(c) acting: {len(X_acting) / fps_acting:.0f} s synthesised by {source}, every second",
                      fontsize=10)
    fig.tight_layout()
    return fig
