"""The README shows what the tree holds, and its example runs."""
import re

from vlmm import _readme
from vlmm.paths import ROOT

README = (ROOT / "README.md").read_text()


def test_generated_blocks_are_in_sync():
    assert _readme.blocks_in_sync(), "README blocks differ from their files: run `make readme`"
    table = (ROOT / "figures" / "table_paper_vs_replication.md").read_text()
    assert table.strip() and table in README


def test_every_picture_and_link_exists():
    targets = re.findall(r"\]\(([^)#\s]+)\)", README)
    assert targets
    for target in targets:
        if target.startswith(("http://", "https://")):
            continue
        assert (ROOT / target).exists(), f"README links to {target}, which is not in the tree"


def test_the_example_runs(tmp_path, monkeypatch, capsys):
    code = README.split("## Using the library on your own sequences")[1].split("```python")[1]
    code = code.split("```")[0]
    monkeypatch.chdir(tmp_path)
    exec(compile(code, "README example", "exec"), {})
    out = capsys.readouterr().out.splitlines()
    assert len(out) == 3 and (tmp_path / "model.json").exists()
