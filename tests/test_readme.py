"""The README shows what the tree holds, and its example runs."""
import re

import pytest

from tools import readme as _readme
from vlmm.paths import ROOT

README = (ROOT / "README.md").read_text()


def test_generated_blocks_are_in_sync():
    assert _readme.blocks_in_sync(), "README blocks differ from their files: run `make readme`"
    table = (ROOT / "figures" / "table_paper_vs_replication.md").read_text()
    assert table.strip() and table in README


def test_a_missing_source_is_an_error_naming_it_and_its_command(tmp_path, monkeypatch):
    monkeypatch.setitem(_readme.FILES, "notebook_timings", tmp_path / "bench" / "notebook_timings.md")
    monkeypatch.setattr(_readme, "ROOT", tmp_path)
    guide = "intro\n<!-- notebook_timings:start -->\nold\n<!-- notebook_timings:end -->\n"
    with pytest.raises(FileNotFoundError, match=r"bench/notebook_timings\.md is missing.*`make bench` writes it"):
        _readme.render(guide)
    # With its source the block is filled, and a document without the block does not need the source.
    (tmp_path / "bench").mkdir()
    (tmp_path / "bench" / "notebook_timings.md").write_text("| notebook | s |\n")
    assert _readme.render(guide) == guide.replace("old\n", "| notebook | s |\n")
    assert _readme.render("no blocks here\n") == "no blocks here\n"
    with pytest.raises(ValueError, match="unknown generated blocks \\['timing'\\]"):
        _readme.render("<!-- timing:start -->\n<!-- timing:end -->\n")


def test_every_picture_and_link_exists():
    targets = re.findall(r"\]\(([^)#\s]+)\)", README)
    assert targets
    for target in targets:
        if target.startswith(("http://", "https://")):
            continue
        assert (ROOT / target).exists(), f"README links to {target}, which is not in the tree"


def test_the_examples_run(tmp_path, monkeypatch, capsys):
    section = README.split("## Using the library on your own sequences")[1].split("\n## ")[0]
    blocks = [b.split("```")[0] for b in section.split("```python")[1:]]
    assert len(blocks) == 2 and len(blocks[0].strip().splitlines()) <= 12
    monkeypatch.chdir(tmp_path)
    scope = {}
    for code in blocks:
        exec(compile(code, "README example", "exec"), scope)
    out = capsys.readouterr().out.splitlines()
    assert out[0] == "(100, 2) (8, 25, 2)" and 0 < float(out[1]) < 0.2 and len(out) == 3
    assert (tmp_path / "model.json").exists()
    # The structured model is a drop-in replacement on the same data.
    structured = scope["StructuredModel"](n_prototypes=24, lam=10, window=7, max_memory=5, rng=0)
    assert structured.fit(scope["train"]).predict(scope["test"][:50], horizon=25, n_samples=8).shape == (8, 25, 2)


def test_the_motion_capture_example_runs(tmp_path, monkeypatch, capsys):
    section = README.split("## Your own motion capture in")[1].split("\n## ")[0]
    (code,) = [b.split("```")[0] for b in section.split("```python")[1:]]
    assert len(code.strip().splitlines()) <= 10
    monkeypatch.chdir(tmp_path)
    scope = {}
    exec(compile(code, "README motion example", "exec"), scope)
    assert 0 < float(capsys.readouterr().out.strip()) < 0.2
    assert scope["X"].shape[0] == 250 and scope["X"].shape[2] == 3
