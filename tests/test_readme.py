"""The README is a way in and shows what the tree holds; the site's pages hold the rest, and their examples run."""
import re

import pytest

from tools import readme as _readme
from vlmm.study.paths import ROOT

README = (ROOT / "README.md").read_text()
GUIDE = ROOT / "notebooks" / "README.md"
# The course website's pages beside its front page (book/index.md), each in its toctree.
PAGES = sorted(p for p in (ROOT / "book").glob("*.md") if p.name != "index.md")
LIBRARY = (ROOT / "book" / "library.md").read_text()
# The README is where a reader starts: it stays short, and the long tables live on the site's pages.
README_MAX_BYTES = 15_000


def test_generated_blocks_are_in_sync():
    assert _readme.blocks_in_sync(), "generated blocks differ from their files: run `make readme`"
    table = (ROOT / "figures" / "table_paper_vs_replication.md").read_text()
    assert table.strip() and table in _readme.REPORT.read_text()
    for name in ("thumbnails", "verdicts"):
        assert f"<!-- {name}:start -->" in README
    assert "<!-- gallery:start -->" in _readme.REPORT.read_text()
    assert "<!-- bench:start -->" in _readme.BENCHMARKS.read_text()


def test_the_readme_is_short_and_points_to_the_rest():
    size = len(README.encode())
    assert size <= README_MAX_BYTES, f"README.md is {size} bytes, over {README_MAX_BYTES}: move detail to book/"
    assert "## Students start here" in README and "make lab" in README and "00-vlmm-primer" in README
    for target in ["notebooks/README.md", *(p.relative_to(ROOT).as_posix() for p in PAGES)]:
        assert f"]({target})" in README, f"the README does not link to {target}"
    # Each page is on the site, in the front page's navigation.
    index = (ROOT / "book" / "index.md").read_text()
    for page in PAGES:
        assert re.search(rf"(?m)^book/{page.stem}$", index), f"book/index.md's toctree leaves out {page.name}"
    # What the README used to hold is on a page now: every section is somewhere a reader finds it.
    moved = {"Departures from the paper": "report", "The same numbers on every machine": "report",
             "The paper against the replication": "report", "Measured speed": "benchmarks",
             "Using the library on your own sequences": "library", "Your own motion capture in": "library",
             "Layout": "library"}
    for section, page in moved.items():
        assert f"\n## {section}\n" in (ROOT / "book" / f"{page}.md").read_text(), f"{section} is not in {page}"
    for section in ("Changing a chapter: work on a copy", "The course website", "Learning objectives",
                    "Study plans", "Before you start"):
        assert f"\n## {section}\n" in GUIDE.read_text(), f"the course guide has no section {section}"


def test_the_gallery_is_linked_thumbnails_with_alt_text():
    block = README.split("<!-- thumbnails:start -->")[1].split("<!-- thumbnails:end -->")[0]
    thumbnails = re.findall(r"\[!\[([^\]]*)\]\(([^)]+)\)\]\(([^)]+)\)", block)
    assert len(thumbnails) == len(_readme.GALLERY)
    for alt, image, link in thumbnails:
        assert alt.strip() and image == link and image.startswith("figures/")
    # In a page of book/ the same blocks link one folder up.
    assert "](../figures/" in _readme.block("gallery", "../") and "](figures/" not in _readme.block("gallery", "../")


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


@pytest.mark.parametrize("doc", [ROOT / "README.md", GUIDE, *PAGES], ids=lambda p: p.relative_to(ROOT).as_posix())
def test_every_picture_and_link_exists(doc):
    targets = re.findall(r"\]\(([^)#\s]+)\)", doc.read_text())
    assert targets
    for target in targets:
        if target.startswith(("http://", "https://")):
            continue
        assert (doc.parent / target).exists(), f"{doc.name} links to {target}, which is not in the tree"


def test_the_guide_s_study_time_totals_are_the_sums_of_its_table():
    guide = GUIDE.read_text()
    minutes = {int(n): int(m) for n, m in re.findall(r"(?m)^\| \[(\d\d) · .*\| (\d+) min \|$", guide)}
    assert sorted(minutes) == list(range(15)), "every chapter has a study time"
    core = sum(m for n, m in minutes.items() if n <= 6)
    optional = sum(m for n, m in minutes.items() if n >= 7)
    assert f"core chapters (00–06) take\n**{core} min**" in guide
    assert f"the optional ones (07–14) **{optional} min**" in guide


def test_the_examples_run(tmp_path, monkeypatch, capsys):
    section = LIBRARY.split("## Using the library on your own sequences")[1].split("\n## ")[0]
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
    section = LIBRARY.split("## Your own motion capture in")[1].split("\n## ")[0]
    (code,) = [b.split("```")[0] for b in section.split("```python")[1:]]
    assert len(code.strip().splitlines()) <= 10
    monkeypatch.chdir(tmp_path)
    scope = {}
    exec(compile(code, "README motion example", "exec"), scope)
    assert 0 < float(capsys.readouterr().out.strip()) < 0.2
    assert scope["X"].shape[0] == 250 and scope["X"].shape[2] == 3


def test_the_reports_gallery_is_thumbnails_linking_to_each_figure():
    block = _readme.block("gallery", "../")
    cells = re.findall(r"^\| \[!\[([^\]]+)\]\(([^)]+)\)\]\(([^)]+)\) \|", block, re.M)
    assert len(cells) == len(_readme.GALLERY)
    assert all(alt.strip() and image == link and not alt.startswith("(") for alt, image, link in cells)
