"""The layout: the library apart from the study, no import cycle, a light import."""
import json
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tools"))
import imports  # noqa: E402  (tools/imports.py)

HEAVY = ("cv2", "pyvista", "matplotlib", "pandas", "sklearn", "numba", "scipy", "vlmm.study")


def _loaded_after(code):
    """The heavy modules a fresh interpreter has loaded after running ``code``."""
    probe = f"{code}\nimport json, sys\nprint(json.dumps(sorted(m for m in {HEAVY!r} if m in sys.modules)))"
    out = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True, check=True, cwd=ROOT)
    return json.loads(out.stdout.strip().splitlines()[-1])


def test_the_library_never_imports_the_study_and_nothing_imports_in_a_circle():
    assert imports.check() == []


def test_the_checker_sees_a_circle_and_a_reach_into_the_study():
    edges = {"vlmm.a": {"vlmm.b"}, "vlmm.b": {"vlmm.a"}, "vlmm.c": {"vlmm.study.d"}, "vlmm.study.d": set()}
    assert imports.cycles(edges) == [["vlmm.a", "vlmm.b", "vlmm.a"]]
    assert imports.cycles({"vlmm.a": {"vlmm.b"}, "vlmm.b": set()}) == []
    assert not imports.is_library("vlmm.study.d") and imports.is_library("vlmm.c")


def test_import_vlmm_loads_nothing_heavy():
    assert _loaded_after("import vlmm") == []
    assert _loaded_after("from vlmm import VLMM; VLMM(2, 0.0).fit([0, 1, 0, 1])") == []


def test_the_public_names_load_on_first_use():
    import vlmm
    for name in vlmm.__all__:
        assert getattr(vlmm, name) is not None
    assert set(vlmm.__all__) <= set(dir(vlmm))
    with pytest.raises(AttributeError, match="no attribute 'datasets'"):
        vlmm.datasets  # noqa: B018  (the replication's data are the study's: vlmm.study.datasets)
    from vlmm.study import datasets
    assert datasets.__name__ == "vlmm.study.data.datasets"
