"""The three environment files agree, the test commands are the strict ones, and a student's install is enough."""
import ast
import importlib.metadata
import json
import os
import re
import subprocess
import sys
import tomllib

import yaml
from packaging.requirements import Requirement
from packaging.utils import canonicalize_name

from vlmm.study.paths import ROOT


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
    extras = project["optional-dependencies"]
    assert {"course", "site", "test"} <= set(extras)
    for dep in project["dependencies"] + [d for group in extras.values() for d in group]:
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


def _third_party(code):
    """Top-level names of the modules that code imports, without the standard library and vlmm."""
    names = set()
    for node in ast.walk(ast.parse(code)):
        if isinstance(node, ast.Import):
            names |= {a.name.split(".")[0] for a in node.names}
        elif isinstance(node, ast.ImportFrom) and node.level == 0:
            names.add(node.module.split(".")[0])
    return names - set(sys.stdlib_module_names) - {"vlmm"}


def _closure(requirements):
    """Every installed distribution that installing these requirements brings in (no extras of theirs)."""
    seen, stack = set(), [Requirement(r) for r in requirements]
    while stack:
        req = stack.pop()
        name = canonicalize_name(req.name)
        if name in seen or (req.marker and not req.marker.evaluate({"extra": ""})):
            continue
        seen.add(name)
        stack += [Requirement(r) for r in importlib.metadata.distribution(name).requires or []]
    return seen


def test_the_course_install_holds_what_the_notebooks_and_the_library_import():
    """`pip install -e ".[course]"` (what `make lab` installs) runs every chapter and solution, and no more."""
    project = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]
    course = _closure(project["dependencies"] + project["optional-dependencies"]["course"])
    modules = set()
    for path in sorted((ROOT / "vlmm").rglob("*.py")):
        modules |= _third_party(path.read_text())
    for path in sorted((ROOT / "notebooks").glob("**/[0-9][0-9]-*.ipynb")):
        for cell in json.loads(path.read_text())["cells"]:
            if cell["cell_type"] == "code":
                source = "".join(cell["source"])
                modules |= _third_party(re.sub(r"(?m)^\s*[%!].*$", "", source))
                if ".to_markdown(" in source:  # pandas imports tabulate for it
                    modules.add("tabulate")
    providers = importlib.metadata.packages_distributions()
    for module in sorted(modules):
        dists = {canonicalize_name(d) for d in providers.get(module, [])}
        assert dists & course, f"{module} is imported, but no package of the [course] install provides it"
    # Jupyter's kernel and JupyterLab are in; building the site and testing are not.
    assert {"jupyterlab", "ipykernel"} <= course
    assert not {"sphinx", "selenium", "pytest", "nbval", "hypothesis"} & course


def test_make_lab_installs_the_course_and_runs_as_root():
    out = subprocess.run(["make", "-n", "--no-print-directory", "-W", "pyproject.toml", "lab"], cwd=ROOT,
                         capture_output=True, text=True, check=True).stdout
    assert "pip install --quiet -c requirements.txt -e '.[course]'" in out
    lab = next(line for line in out.splitlines() if "jupyter lab notebooks" in line)
    assert ("--allow-root" in lab) == (os.geteuid() == 0)
    # The figures a chapter saves in the lab go to a scratch folder, never over the committed ones.
    assert re.search(r"VLMM_FIGURES=\S*/\.tmp/lab/figures ", lab)
