"""Off-screen 3-D rendering of marker data as a humanoid, with pyvista.

Limbs are the bones between markers drawn as tubes, joints as spheres, the
head a sphere at the head marker, standing on a floor disc. The meshes are
built once and only their points move from frame to frame, so animating a
sequence costs one render per frame. Rendering is off-screen through EGL (no
display needed); the same input gives the same pixels.
"""
import os

os.environ.setdefault("VTK_DEFAULT_OPENGL_WINDOW", "vtkEGLRenderWindow")

import numpy as np  # noqa: E402
import pyvista as pv  # noqa: E402

from .. import _io  # noqa: E402
from ..data.markers import BONES, MARKERS  # noqa: E402

pv.OFF_SCREEN = True
# Camera in object-centred coordinates (pelvis at the origin, facing +y, z up):
# in front, to the person's left, a little above.
CAMERA = [(1.8, 4.2, 0.9), (0.0, 0.0, -0.1), (0.0, 0.0, 1.0)]
LIMB = "#4a79b0"
JOINT = "#24466e"
HEAD = "#e0b48c"
HEAD_RADIUS = 0.11
_IDX = {m: i for i, m in enumerate(MARKERS)}
# Bones drawn as lines between points; point 13 is the neck (mid-shoulders).
_LINES = [(_IDX[a], _IDX[b]) for a, b in BONES if a != "head"] + [(13, _IDX["head"])]


def _skeleton_points(X):
    neck = 0.5 * (X[_IDX["l_shoulder"]] + X[_IDX["r_shoulder"]])
    return np.vstack([X, neck])


def _floor_z(X):
    # Object-centred data put the pelvis at the origin: the floor goes under the feet.
    return float(X[[_IDX["l_ankle"], _IDX["r_ankle"]], 2].min()) - 0.07


class _Scene:
    """A plotter holding one humanoid whose pose can be changed in place."""

    def __init__(self, window_size):
        self.plotter = pv.Plotter(off_screen=True, window_size=list(window_size))
        self.plotter.set_background("white")
        zero = np.zeros((14, 3))
        lines = np.hstack([[2, a, b] for a, b in _LINES])
        self.bones = pv.PolyData(zero.copy(), lines=lines)
        self.joints = pv.PolyData(zero[:13][[i for i, m in enumerate(MARKERS) if m != "head"]].copy())
        self.head_template = pv.Sphere(radius=HEAD_RADIUS, theta_resolution=24, phi_resolution=16)
        self.head = self.head_template.copy()
        self.floor_template = pv.Disc(center=(0, 0, 0), inner=0, outer=0.6, normal=(0, 0, 1), c_res=48)
        self.floor = self.floor_template.copy()
        p = self.plotter
        p.add_mesh(self.floor, color="#e6e6e6")
        p.add_mesh(self.bones, color=LIMB, line_width=9, render_lines_as_tubes=True)
        p.add_mesh(self.joints, color=JOINT, point_size=13, render_points_as_spheres=True)
        p.add_mesh(self.head, color=HEAD, smooth_shading=True)
        p.camera_position = CAMERA
        p.camera.view_angle = 26.0

    def pose(self, X):
        X = np.asarray(X, float)
        self.bones.points = _skeleton_points(X)
        self.joints.points = X[[i for i, m in enumerate(MARKERS) if m != "head"]]
        self.head.points = self.head_template.points + X[_IDX["head"]]
        self.floor.points = self.floor_template.points + np.array([0.0, 0.0, _floor_z(X)])
        self.plotter.render()


def render(poses, window_size=(260, 340)):
    """Render each pose to an RGB image with the same camera.

    Parameters
    ----------
    poses : sequence of ndarray, shape (13, 3)
        Markers in the order of :data:`vlmm.synthetic.markers.MARKERS`, metres.

    Returns
    -------
    list of ndarray of uint8, shape (h, w, 3)
    """
    scene = _Scene(window_size)
    images = []
    for X in poses:
        scene.pose(X)
        images.append(scene.plotter.screenshot(return_img=True))
    scene.plotter.close()
    return images


def animate(poses, path, fps=25, window_size=(260, 340)):
    """Write an animated GIF of a pose sequence (atomically) and return its path."""
    with _io.atomic_path(path) as tmp:
        scene = _Scene(window_size)
        scene.plotter.open_gif(str(tmp), fps=fps)
        for X in poses:
            scene.pose(X)
            scene.plotter.write_frame()
        scene.plotter.close()
    return path
