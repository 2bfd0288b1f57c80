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
