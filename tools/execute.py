"""Execute notebooks top to bottom in place, atomically: ``python tools/execute.py [--output DIR] NOTEBOOK...``.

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

# nbformat imports jsonschema, which imports rfc3987_syntax (if installed, as jupyterlab's dependencies
# install it) only to offer an "iri" format check; building that module's grammar takes 0.85 s of this
# process's 2.1 s on this machine (python -X importtime), paid once per notebook. nbformat's notebook
# schema has no "iri" formats, so without it validation is the same.
sys.modules.setdefault("rfc3987_syntax", None)

import nbformat  # noqa: E402
from nbclient import NotebookClient  # noqa: E402


def coalesce_streams(nb):
    """Merge consecutive stdout (or stderr) outputs of a cell into one, as nbconvert's ``coalesce_streams``.

    How the kernel splits one cell's printing into messages depends on timing
    (under load a ``print`` may arrive as its text and its newline apart), so
    without this a rerun on a busy machine could store the same text
    differently.
    """
    for cell in nb.cells:
        merged = []
        for out in cell.get("outputs", []):
            if (out.output_type == "stream" and merged and merged[-1].output_type == "stream"
                    and merged[-1].name == out.name):
                merged[-1].text += out.text
            else:
                merged.append(out)
        if "outputs" in cell:
            cell.outputs = merged
    return nb


def execute(path, timeout=600, output=None):
    """Execute the notebook at ``path`` (its folder the kernel's working directory) and write it back, or into
    the folder ``output`` (``make bench`` times chapters so, leaving the tree as it was)."""
    path = Path(path)
    target = path if output is None else Path(output) / path.name
    nb = nbformat.read(path, as_version=4)
    NotebookClient(nb, timeout=timeout, kernel_name="python3", record_timing=False, store_widget_state=False,
                   resources={"metadata": {"path": str(path.parent)}}).execute()
    coalesce_streams(nb)
    # Atomic, as vlmm._io writes (not imported here: this process stays light).
    fd, tmp = tempfile.mkstemp(dir=target.parent, prefix=f".{path.name}.", suffix=".ipynb")
    try:
        with os.fdopen(fd, "w", encoding="utf-8") as f:
            f.write(nbformat.writes(nb) + "\n")
        os.chmod(tmp, 0o644)
        os.replace(tmp, target)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


if __name__ == "__main__":
    args, output = sys.argv[1:], None
    if args[:1] == ["--output"]:
        output, args = args[1], args[2:]
    for name in args:
        execute(name, output=output)
