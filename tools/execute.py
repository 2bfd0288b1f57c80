"""Execute notebooks top to bottom in place, atomically: ``python tools/execute.py NOTEBOOK...``.

What ``jupyter nbconvert --to notebook --execute --inplace`` does, with the
options the stored outputs need (no per-cell timestamps, no widget state),
through nbclient (the library nbconvert itself executes with) in one light
process: the notebook is written to a temporary file beside it and renamed
over it only when every cell has run, so an interrupted run never leaves a
half-written notebook. A failing cell raises with its traceback, and the
notebook is left as it was.
"""
import os
import sys
import tempfile
from pathlib import Path

import nbformat
from nbclient import NotebookClient


def execute(path, timeout=600):
    path = Path(path)
    nb = nbformat.read(path, as_version=4)
    NotebookClient(nb, timeout=timeout, kernel_name="python3", record_timing=False, store_widget_state=False,
                   resources={"metadata": {"path": str(path.parent)}}).execute()
    # Atomic, as vlmm._io writes (not imported here: this process stays light).
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".ipynb")
    try:
        with os.fdopen(fd, "w", encoding="utf-8") as f:
            f.write(nbformat.writes(nb) + "\n")
        os.chmod(tmp, 0o644)
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


if __name__ == "__main__":
    for name in sys.argv[1:]:
        execute(name)
