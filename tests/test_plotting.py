"""Figure helpers with logic of their own (the drawing itself is checked by the committed figures)."""
import numpy as np

from vlmm.plotting.figures import key_layout


def test_key_layout_puts_the_hub_in_the_centre_and_neighbours_side_by_side():
    # Key 2 is joined to every other key; 0-1 and 3-4 are joined to each other only.
    probs = np.zeros((5, 5))
    for k in (0, 1, 3, 4):
        probs[2, k] = probs[k, 2] = 0.5
    probs[0, 1] = probs[1, 0] = probs[3, 4] = probs[4, 3] = 0.5
    pos = key_layout(probs, radius=3.0)
    np.testing.assert_allclose(pos[2], 0.0)
    ring = [0, 1, 3, 4]
    np.testing.assert_allclose(np.linalg.norm(pos[ring], axis=1), 3.0)
    # Four keys round the circle: neighbours 90 degrees apart, so joined pairs are adjacent.
    side = 3.0 * np.sqrt(2)
    assert np.isclose(np.linalg.norm(pos[0] - pos[1]), side) and np.isclose(np.linalg.norm(pos[3] - pos[4]), side)


def test_key_layout_without_a_hub_is_a_circle():
    probs = np.roll(np.eye(4), 1, axis=1)            # a cycle 0 → 1 → 2 → 3 → 0
    pos = key_layout(probs, radius=2.0)
    np.testing.assert_allclose(np.linalg.norm(pos, axis=1), 2.0)
