"""Reproducibility: regenerated figures match the committed ones; writes are atomic."""
import os
from pathlib import Path

import matplotlib
import numpy as np
import precision
import pytest
from matplotlib.testing.compare import compare_images

from vlmm import _io
from vlmm.study import calibration, claims, plotting
from vlmm.study.paths import COMMITTED_FIGURES

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

REGENERATED = os.environ.get("VLMM_REGENERATED")
# Written by the replicate study (python -m vlmm.study.claims) and by `make fragility` (tools/portability.py), not by a
# notebook: tests/test_claims.py re-runs a replicate of each data set, and checks fragility.csv is current.
FRAGILITY = ("fragility.csv", "fragility_causes.csv")
MADE_ELSEWHERE = (*claims.OUTPUTS, *claims.STUDY, *calibration.OUTPUTS, *FRAGILITY)
# RMS tolerance for PNGs: an identical re-render gives 0, an anti-aliasing
# change about 7, a real change (a moved curve, a 5° camera turn) 20 or more.
PNG_TOLERANCE = 5.0


@pytest.mark.skipif(not REGENERATED, reason="set VLMM_REGENERATED (make test does) to compare")
def test_regenerated_figures_match_committed():
    regen = Path(REGENERATED)
    committed = sorted(p for p in COMMITTED_FIGURES.iterdir()
                       if p.suffix in (".png", ".csv", ".gif", ".md") and p.name not in MADE_ELSEWHERE)
    assert committed, "no committed figures"
    missing = [p.name for p in committed if not (regen / p.name).exists()]
    assert not missing, f"the notebooks no longer write {missing}"
    extra = [p.name for p in regen.iterdir() if not (COMMITTED_FIGURES / p.name).exists()]
    assert not extra, f"the notebooks write {extra}, which are not committed"
    for path in committed:
        new = regen / path.name
        if path.suffix == ".png":
            if new.read_bytes() == path.read_bytes():
                continue  # the same bytes: the same image (decoding both and comparing took 3.7 s in all)
            result = compare_images(str(path), str(new), tol=PNG_TOLERANCE)
            assert result is None, f"{path.name} differs from its regeneration: {result}"
        elif path.suffix == ".gif":
            assert new.stat().st_size > 0
        else:
            # Byte for byte on x86-64; elsewhere the same words and numbers at their shown precision.
            assert precision.same(path.read_bytes(), new.read_bytes()), f"{path.name} differs from its regeneration"


def test_shown_precision(monkeypatch):
    """Off x86-64 the comparison allows one unit in the last shown digit, never a changed word or count."""
    monkeypatch.setenv("VLMM_SHOWN_PRECISION", "1")
    assert not precision.exact()
    committed = "claim,value,verdict\nfig4,0.847,holds\nkeys,5,\nsd,1.2e-05,\n"
    assert precision.same(committed, committed.replace("0.847", "0.848").replace("1.2e-05", "1.3e-05"))
    for changed in (committed.replace("0.847", "0.849"), committed.replace("holds", "fails"),
                    committed.replace("keys,5,", "keys,6,"), committed.replace("1.2e-05", "1.4e-05")):
        assert not precision.same(committed, changed)
    monkeypatch.delenv("VLMM_SHOWN_PRECISION")
    if precision.exact():
        assert not precision.same(committed, committed.replace("0.847", "0.848"))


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
