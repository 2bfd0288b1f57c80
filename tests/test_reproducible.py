"""Reproducibility: regenerated figures match the committed ones; writes are atomic."""
import os
from pathlib import Path

import matplotlib
import numpy as np
import pytest
from matplotlib.testing.compare import compare_images

from vlmm import _io, claims, plotting
from vlmm.paths import COMMITTED_FIGURES

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

REGENERATED = os.environ.get("VLMM_REGENERATED")
# RMS tolerance for PNGs: an identical re-render gives 0, an anti-aliasing
# change about 7, a real change (a moved curve, a 5° camera turn) 20 or more.
PNG_TOLERANCE = 5.0


@pytest.mark.skipif(not REGENERATED, reason="set VLMM_REGENERATED (make test does) to compare")
def test_regenerated_figures_match_committed():
    regen = Path(REGENERATED)
    # The replicate study's CSVs are written by `python -m vlmm.claims`, not by a
    # notebook; tests/test_claims.py re-runs a replicate of each data set instead.
    committed = sorted(p for p in COMMITTED_FIGURES.iterdir()
                       if p.suffix in (".png", ".csv", ".gif", ".md") and p.name not in claims.OUTPUTS)
    assert committed, "no committed figures"
    missing = [p.name for p in committed if not (regen / p.name).exists()]
    assert not missing, f"the notebooks no longer write {missing}"
    extra = [p.name for p in regen.iterdir() if not (COMMITTED_FIGURES / p.name).exists()]
    assert not extra, f"the notebooks write {extra}, which are not committed"
    for path in committed:
        new = regen / path.name
        if path.suffix == ".png":
            result = compare_images(str(path), str(new), tol=PNG_TOLERANCE)
            assert result is None, f"{path.name} differs from its regeneration: {result}"
        elif path.suffix == ".gif":
            assert new.stat().st_size > 0
        else:
            assert new.read_bytes() == path.read_bytes(), f"{path.name} differs from its regeneration"


def test_savefig_writes_the_same_bytes_twice(tmp_path):
    def draw():
        fig, ax = plt.subplots(figsize=(3, 2))
        ax.plot(np.arange(10) ** 2, marker="o")
        ax.set_title("x²")
        plotting.save(fig, "a.png", folder=tmp_path)
        plt.close(fig)
        return (tmp_path / "a.png").read_bytes()
    assert draw() == draw()


def test_interrupted_writes_leave_the_old_file(tmp_path, monkeypatch):
    target = tmp_path / "figure.png"
    target.write_bytes(b"old")
    fig, ax = plt.subplots()

    def broken(path, **kwargs):
        Path(path).write_bytes(b"half a pn")
        raise KeyboardInterrupt
    monkeypatch.setattr(fig, "savefig", broken)
    with pytest.raises(KeyboardInterrupt):
        plotting.save(fig, "figure.png", folder=tmp_path)
    plt.close(fig)
    assert target.read_bytes() == b"old"
    assert [p.name for p in tmp_path.iterdir()] == ["figure.png"]  # no temporary left behind

    with pytest.raises(ZeroDivisionError):
        with _io.atomic_path(tmp_path / "data.csv") as tmp:
            tmp.write_text("a,b\n1,")
            1 / 0
    assert not (tmp_path / "data.csv").exists()
    assert [p.name for p in tmp_path.iterdir()] == ["figure.png"]
