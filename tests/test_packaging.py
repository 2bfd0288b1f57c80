"""The three environment files agree, and the test commands are the strict ones."""
import re
import tomllib

import yaml
from packaging.requirements import Requirement
from packaging.utils import canonicalize_name

from vlmm.paths import ROOT


def pins():
    out = {}
    for line in (ROOT / "requirements.txt").read_text().splitlines():
        line = line.split("#")[0].strip()
        if line:
            req = Requirement(line)
            spec = list(req.specifier)
            assert len(spec) == 1 and spec[0].operator == "==", f"{line}: pin exactly with =="
            out[canonicalize_name(req.name)] = spec[0].version
    return out


def test_requirements_satisfy_pyproject():
    project = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]
    pinned = pins()
    for dep in project["dependencies"] + project["optional-dependencies"]["test"]:
        req = Requirement(dep)
        name = canonicalize_name(req.name)
        assert name in pinned, f"{req.name} is a dependency but not pinned in requirements.txt"
        assert req.specifier.contains(pinned[name]), f"{name}=={pinned[name]} violates {dep}"
    assert "3.11" in project["requires-python"] or project["requires-python"] == ">=3.11"


def test_environment_yml_uses_requirements_and_package():
    env = yaml.safe_load((ROOT / "environment.yml").read_text())
    assert env["channels"] == ["conda-forge"]
    deps = env["dependencies"]
    assert "python=3.11" in deps and "pip" in deps
    pip_section = next(d["pip"] for d in deps if isinstance(d, dict))
    assert "-r requirements.txt" in pip_section and "-e ." in pip_section
    apt = (ROOT / "apt.txt").read_text().split()
    assert {"libegl1", "libegl-mesa0", "libgl1-mesa-dri"} <= set(apt)


def test_card_packages_are_pinned():
    card = ["numpy", "scipy", "pandas", "matplotlib", "scikit-image",
            "opencv-contrib-python-headless", "jupyter", "nbval", "pyvista"]
    assert set(card) <= set(pins())


def test_make_test_runs_strict_nbval_and_ci_runs_make_test():
    make = (ROOT / "Makefile").read_text()
    assert "--nbval-lax" not in make
    assert re.search(r"--nbval\b", make) and "--nbval-current-env" in make
    assert "--nbval-sanitize-with notebooks/sanitize.cfg" in make
    assert (ROOT / "notebooks" / "sanitize.cfg").exists()
    ci = (ROOT / ".ci" / "run").read_text()
    assert "make test" in ci
    assert "make test" in (ROOT / "README.md").read_text()
