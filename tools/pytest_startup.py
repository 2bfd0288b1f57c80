"""Loaded first by every pytest process (pyproject.toml's ``addopts``: ``-p tools.pytest_startup``).

nbval imports nbformat, nbformat imports jsonschema, and jsonschema imports
rfc3987_syntax (installed with Jupyter's own dependencies) only to offer an
"iri" format check; building that module's grammar took 2.9 s of a 7.1 s
pytest start on this machine (``python -X importtime``), paid by the
controller and by every xdist worker, three times per ``make test``.
nbformat's notebook schema has no "iri" formats, and no test validates one,
so without it validation is the same (``tools/execute.py`` does the same).
A plugin given with ``-p`` is imported before the installed plugins are.
"""
import sys

sys.modules.setdefault("rfc3987_syntax", None)
