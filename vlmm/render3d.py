"""Off-screen 3-D rendering of marker data as a humanoid, with pyvista.

Limbs are tubes between markers, joints are spheres, the head is a sphere at
the head marker, on a floor disc. Rendering is off-screen through EGL (no
display needed); the same input gives the same pixels.
"""
import os

os.environ.setdefault("VTK_DEFAULT_OPENGL_WINDOW", "vtkEGLRenderWindow")

import numpy as np  # noqa: E402
import pyvista as pv  # noqa: E402

from . import _io  # noqa: E402
from .synthetic.markers import BONES, MARKERS  # noqa: E402

pv.OFF_SCREEN = True
# Camera in object-centred coordinates (pelvis at the origin, facing +y, z up):
# in front, to the person's left, a little above.
CAMERA = [(1.8, 4.2, 0.9), (0.0, 0.0, -0.1), (0.0, 0.0, 1.0)]
LIMB = "#4a79b0"
JOINT = "#24466e"
HEAD = "#e0b48c"


def humanoid(X, limb_radius=0.035, joint_radius=0.045, head_radius=0.11):
    """A mesh of one pose.

    Parameters
    ----------
    X : ndarray, shape (13, 3)
        Markers in the order of :data:`vlmm.synthetic.markers.MARKERS`, metres.

    Returns
    -------
    dict of str to pyvista.PolyData
        ``limbs``, ``joints`` and ``head``.
    """
    X = np.asarray(X, float)
    idx = {m: i for i, m in enumerate(MARKERS)}
    tubes = [pv.Tube(pointa=X[idx[a]], pointb=X[idx[b]], radius=limb_radius, n_sides=16)
             for a, b in BONES if a != "head"]
    neck = 0.5 * (X[idx["l_shoulder"]] + X[idx["r_shoulder"]])
    tubes.append(pv.Tube(pointa=neck, pointb=X[idx["head"]], radius=limb_radius, n_sides=16))
    joints = [pv.Sphere(radius=joint_radius, center=X[i], theta_resolution=16, phi_resolution=12)
              for i, m in enumerate(MARKERS) if m != "head"]
    head = pv.Sphere(radius=head_radius, center=X[idx["head"]], theta_resolution=24, phi_resolution=16)
    return dict(limbs=pv.merge(tubes), joints=pv.merge(joints), head=head)


def _floor(X):
    # Object-centred data put the pelvis at the origin: the floor goes under the feet.
    ankles = [MARKERS.index("l_ankle"), MARKERS.index("r_ankle")]
    return float(X[ankles, 2].min()) - 0.07


def _scene(plotter, X):
    floor_z = _floor(X)
    mesh = humanoid(X)
    plotter.add_mesh(mesh["limbs"], color=LIMB, smooth_shading=True)
    plotter.add_mesh(mesh["joints"], color=JOINT, smooth_shading=True)
    plotter.add_mesh(mesh["head"], color=HEAD, smooth_shading=True)
    plotter.add_mesh(pv.Disc(center=(0, 0, floor_z), inner=0, outer=1.0, normal=(0, 0, 1), c_res=48),
                     color="#d9d9d9")


def render(poses, window_size=(260, 340)):
    """Render each pose to an RGB image with the same camera.

    Parameters
    ----------
    poses : sequence of ndarray, shape (13, 3)

    Returns
    -------
    list of ndarray of uint8, shape (h, w, 3)
    """
    poses = [np.asarray(p, float) for p in poses]
    images = []
    for X in poses:
        plotter = pv.Plotter(off_screen=True, window_size=list(window_size))
        plotter.set_background("white")
        _scene(plotter, X)
        plotter.camera_position = CAMERA
        plotter.camera.view_angle = 26.0
        images.append(plotter.screenshot(return_img=True))
        plotter.close()
    return images


def animate(poses, path, fps=25, window_size=(260, 340)):
    """Write an animated GIF of a pose sequence (atomically) and return its path."""
    poses = [np.asarray(p, float) for p in poses]
    with _io.atomic_path(path) as tmp:
        plotter = pv.Plotter(off_screen=True, window_size=list(window_size))
        plotter.set_background("white")
        plotter.open_gif(str(tmp), fps=fps)
        for X in poses:
            plotter.clear_actors()
            _scene(plotter, X)
            plotter.camera_position = CAMERA
            plotter.camera.view_angle = 26.0
            plotter.write_frame()
        plotter.close()
    return path
