"""The off-screen humanoid (vlmm/study/plotting/humanoid.py): skeletons, rendering, GIFs and notebook 11's strips."""
import matplotlib
import numpy as np
import pytest
from PIL import Image

from vlmm.motion import from_configuration
from vlmm.study import datasets
from vlmm.study.data.markers import MARKERS
from vlmm.study.plotting import humanoid

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

WINDOW = (60, 80)


@pytest.fixture(scope="module")
def poses():
    """Poses of the synthetic capture (13 markers, object-centred metres): two a second apart."""
    return from_configuration(datasets.load("markers").train[0].C[[0, 50]])


def _gait_pose():
    """The 14 gait markers standing: trunk and pelvis above the hips, legs apart in y (left +, right -)."""
    at = {"C7": (0.0, -0.05, 0.55), "JN": (0.0, 0.08, 0.45), "LASIS": (0.12, 0.1, 0.0), "RASIS": (-0.12, 0.1, 0.0),
          "LPSIS": (0.05, -0.1, 0.02), "RPSIS": (-0.05, -0.1, 0.02)}
    for side, x in (("L", 0.1), ("R", -0.1)):
        at.update({f"{side}LEK": (x, 0.0, -0.45), f"{side}LM": (x, 0.0, -0.85), f"{side}HEE": (x, -0.05, -0.9),
                   f"{side}MT2": (x, 0.15, -0.9)})
    return np.array([at[m] for m in humanoid.GAIT.names], float)


def _coloured(image, channel, other, by=60):
    """Share of pixels whose ``channel`` exceeds ``other`` by ``by``: how much of a colour an image shows."""
    im = image.astype(int)
    return float(np.mean(im[..., channel] > im[..., other] + by))


def test_skeletons_add_their_derived_points_and_refuse_other_shapes():
    X = np.arange(13 * 3, dtype=float).reshape(13, 3)
    P = humanoid.HUMANOID.points(X)
    assert P.shape == (14, 3) and humanoid.HUMANOID.index("neck") == 13
    np.testing.assert_array_equal(P[13], (X[MARKERS.index("l_shoulder")] + X[MARKERS.index("r_shoulder")]) / 2)
    with pytest.raises(ValueError, match=r"a pose must have shape \(13, 3\), got \(14, 3\)"):
        humanoid.HUMANOID.points(np.zeros((14, 3)))
    G = humanoid.GAIT.points(_gait_pose())
    assert G.shape == (14 + 4, 3)
    np.testing.assert_allclose(G[humanoid.GAIT.index("pelvis")], [0.0, 0.0, 0.01])


def test_render_draws_the_pose_the_same_way_every_time(poses):
    images = humanoid.render(poses, window_size=WINDOW)
    assert [im.shape for im in images] == [(80, 60, 3)] * 2 and images[0].dtype == np.uint8
    figure = np.mean(np.any(images[0] < 250, axis=2))             # not the white background
    assert 0.05 < figure < 0.9
    assert _coloured(images[0], 2, 0) > 0.005                        # the limbs' blue
    assert not np.array_equal(images[0], images[1])                  # another pose, another picture
    np.testing.assert_array_equal(humanoid.render(poses[:1], window_size=WINDOW)[0], images[0])


def test_the_gait_skeleton_draws_its_legs_in_two_colours():
    (image,) = humanoid.render([_gait_pose()], window_size=WINDOW, skeleton=humanoid.GAIT)
    # The left leg vermillion (red well above blue), the right leg blue (blue well above red).
    assert _coloured(image, 0, 2) > 0.005 and _coloured(image, 2, 0) > 0.005


def test_animate_writes_one_gif_frame_per_pose(poses, tmp_path):
    path = humanoid.animate(list(poses) * 2, tmp_path / "walk.gif", fps=5, window_size=WINDOW)
    assert path == tmp_path / "walk.gif" and not list(tmp_path.glob("*.tmp*"))
    with Image.open(path) as gif:
        assert (gif.format, gif.size, gif.n_frames) == ("GIF", WINDOW, 4)
        assert gif.info["duration"] == 200                             # 5 frames a second


def test_synthesis_strips_show_both_recordings(poses):
    X_gait = np.repeat(_gait_pose()[None], 30, axis=0)               # 0.3 s at 100 fps
    X_acting = np.repeat(poses[:1], 25, axis=0)                       # 2.5 s at 10 fps
    fig = humanoid.synthesis_strips(X_gait, X_acting, 100, 10, source="a test")
    try:
        a, b, c = fig.axes
        assert a.get_title().startswith("(a) gait: 0 s synthesised by a test, every 0.1 s")
        assert b.get_title() == "(b) gait: its first second rendered, every 0.1 s"
        assert c.get_title() == "(c) acting: 2 s synthesised by a test, every second"
        # Frames 0, 10, 20 of each, rendered at 150 x 210 and set side by side.
        assert [t.get_text() for t in b.texts] == ["0.0 s", "0.1 s", "0.2 s"]
        assert [t.get_text() for t in c.texts] == ["0 s", "1 s", "2 s"]
        assert [ax.get_images()[0].get_array().shape for ax in (b, c)] == [(210, 450, 3)] * 2
    finally:
        plt.close(fig)
