"""tools/execute.py stores a notebook's outputs the same however the kernel split its printing."""
import nbformat
import pytest

from tools.execute import coalesce_streams
from vlmm.study.paths import ROOT

NOTEBOOKS = sorted((ROOT / "notebooks").glob("*.ipynb")) + sorted((ROOT / "notebooks" / "solutions").glob("*.ipynb"))


def _cell(*outputs):
    nb = nbformat.v4.new_notebook()
    nb.cells = [nbformat.v4.new_code_cell("print('a'); print('b')", outputs=list(outputs))]
    return nb


def test_consecutive_streams_of_one_name_are_merged_in_order():
    out = nbformat.v4.new_output
    nb = coalesce_streams(_cell(out("stream", name="stdout", text="a"), out("stream", name="stdout", text="\n"),
                                out("stream", name="stderr", text="w\n"), out("stream", name="stdout", text="b\n")))
    got = [(o.name, o.text) for o in nb.cells[0].outputs]
    assert got == [("stdout", "a\n"), ("stderr", "w\n"), ("stdout", "b\n")]


def test_split_and_whole_printing_are_stored_alike():
    out = nbformat.v4.new_output
    split = coalesce_streams(_cell(out("stream", name="stdout", text="a\n"), out("stream", name="stdout", text="b\n")))
    whole = coalesce_streams(_cell(out("stream", name="stdout", text="a\nb\n")))
    assert split.cells[0].outputs == whole.cells[0].outputs


@pytest.mark.parametrize("path", NOTEBOOKS, ids=lambda p: p.name)
def test_stored_notebooks_are_coalesced(path):
    text = path.read_text()
    nb = coalesce_streams(nbformat.reads(text, as_version=4))
    assert nbformat.writes(nb) + "\n" == text, f"{path.name}: re-execute it with tools/execute.py"


def test_output_folder_leaves_the_notebook_and_runs_in_its_folder(tmp_path):
    """``--output DIR`` (``make bench``'s chapter timings): the executed copy goes to DIR, the notebook is left
    as it was, and the kernel still starts in the notebook's own folder."""
    from tools.execute import execute
    here, out = tmp_path / "here", tmp_path / "out"
    here.mkdir(), out.mkdir()
    nb = nbformat.v4.new_notebook()
    nb.cells = [nbformat.v4.new_code_cell("import os; print(os.path.basename(os.getcwd()))")]
    nb.metadata["kernelspec"] = {"name": "python3", "display_name": "Python 3", "language": "python"}
    path = here / "a.ipynb"
    nbformat.write(nb, path)
    before = path.read_bytes()
    execute(path, output=out)
    assert path.read_bytes() == before
    ran = nbformat.read(out / "a.ipynb", as_version=4)
    assert ran.cells[0].outputs[0].text == "here\n"
