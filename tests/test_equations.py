"""The equations on the page and the notation page, checked without a kernel.

Every core chapter (00-06) writes the equations it rebuilds as display maths
tagged with the paper's numbers, every equation of the paper that the
chapters implement (2, 3 and 5-14) is written out somewhere, the chapters
link the paper's DOI, no markdown writes a superscript with a literal caret
outside maths or code, the two notation collisions stay resolved, and every
library name the notation page gives exists.
"""
import importlib
import inspect
import re
from dataclasses import fields, is_dataclass

import nbformat
import pytest

import vlmm
from vlmm.study.paths import ROOT

NOTEBOOKS = ROOT / "notebooks"
CORE = sorted(NOTEBOOKS.glob("0[0-6]-*.ipynb"))
CHAPTERS = sorted(NOTEBOOKS.glob("[0-9][0-9]-*.ipynb"))
NOTATION = ROOT / "book" / "notation.md"
DOI = "https://doi.org/10.1006/cviu.2000.0894"
#: The equations of the paper the chapters implement (issue 21); 4 is written too.
IMPLEMENTED = [2, 3, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14]
DISPLAY = re.compile(r"\$\$(.+?)\$\$", re.S)


def markdown(path):
    nb = nbformat.read(path, as_version=4)
    return "\n\n".join("".join(c.source) for c in nb.cells if c.cell_type == "markdown")


def outside_maths_and_code(text):
    """The text with display and inline maths, code blocks and inline code removed."""
    text = re.sub(r"```.*?```", " ", text, flags=re.S)
    text = DISPLAY.sub(" ", text)
    text = re.sub(r"`[^`]*`", " ", text)
    return re.sub(r"\$[^$\n]+\$", " ", text)


def test_there_are_seven_core_chapters():
    assert [p.name[:2] for p in CORE] == ["00", "01", "02", "03", "04", "05", "06"]


@pytest.mark.parametrize("chapter", CORE, ids=lambda p: p.stem)
def test_core_chapter_writes_display_equations_with_numbers_and_code(chapter):
    text = markdown(chapter)
    displays = DISPLAY.findall(text)
    assert displays, f"{chapter.name} has no $$ display equation"
    assert any(re.search(r"\\tag\{\d+\}", d) for d in displays), f"{chapter.name}: no display carries a paper number"
    assert re.search(r"\]\(\.\./vlmm/[\w/]+\.py\)", text), f"{chapter.name} links no code that computes its equations"
    assert DOI in text, f"{chapter.name} does not link the paper's DOI"


def test_every_implemented_equation_is_written_out_with_its_number():
    tags = {}
    for chapter in CORE:
        for display in DISPLAY.findall(markdown(chapter)):
            for number in re.findall(r"\\tag\{(\d+)\}", display):
                tags.setdefault(int(number), []).append(chapter.name[:2])
    missing = [n for n in IMPLEMENTED if n not in tags]
    assert not missing, f"equations {missing} are not written out as display maths in chapters 00-06"


def test_the_guide_and_the_primer_link_the_doi():
    assert DOI in (NOTEBOOKS / "README.md").read_text()
    assert DOI in markdown(NOTEBOOKS / "00-vlmm-primer.ipynb")


@pytest.mark.parametrize("chapter", CHAPTERS, ids=lambda p: p.stem)
def test_no_literal_carets_outside_maths(chapter):
    """`P(α_ij^l | s k_i)` in plain text is a superscript nobody typeset."""
    carets = re.findall(r"\S*\^\S*", outside_maths_and_code(markdown(chapter)))
    assert not carets, f"{chapter.name}: write these as $…$ maths: {carets}"


def test_maths_delimiters_are_balanced():
    for chapter in CHAPTERS:
        text = DISPLAY.sub(" ", markdown(chapter))
        text = re.sub(r"```.*?```|`[^`]*`", " ", text, flags=re.S)
        assert text.count("$") % 2 == 0, f"{chapter.name} has an unmatched $"


def test_the_collisions_stay_resolved():
    """ε is only the threshold and τ only the transition function: the empty memory is ∅, the temperature κ."""
    from vlmm.study.plotting import memory_label
    assert memory_label(()) == "∅" and memory_label((0, 1), "AB") == "A B"
    for chapter in CHAPTERS:
        text = markdown(chapter)
        for sentence in re.split(r"(?<=[.;:])\s", text):
            if "softmin" in sentence or "temperature" in sentence:
                assert "τ" not in sentence and "\\tau" not in sentence, (
                    f"{chapter.name}: the softmin temperature is κ, not τ: {sentence!r}")
            assert not re.search(r"empty memory[^.]{0,20}\bε", sentence), f"{chapter.name}: {sentence!r}"


# ---------------------------------------------------------------- the notation page
def notation_rows():
    rows = [line for line in NOTATION.read_text().splitlines() if line.startswith("| ") and "---" not in line]
    return [[cell.strip() for cell in row.strip("|").split(" | ")] for row in rows]


def library_names():
    names = set()
    for cells in notation_rows():
        if cells[-1] in ("library", "computed by"):
            continue
        names.update(re.findall(r"`([A-Za-z_][\w.]*)`", cells[-1]))
    return sorted(names)


def resolve(name):
    """The object a dotted name refers to: ``vlmm.module.obj.attr`` or a name exported by ``vlmm``."""
    parts = name.split(".")
    if parts[0] == "vlmm":
        for cut in range(len(parts), 0, -1):
            try:
                obj = importlib.import_module(".".join(parts[:cut]))
            except ModuleNotFoundError:
                continue
            rest = parts[cut:]
            break
    else:
        obj, rest = vlmm, parts
    for i, part in enumerate(rest):
        if hasattr(obj, part):
            obj = getattr(obj, part)
        elif inspect.isclass(obj) and i == len(rest) - 1 and is_attribute(obj, part):
            return obj
        else:
            raise AttributeError(f"{name}: {obj!r} has no {part!r}")
    return obj


def is_attribute(cls, name):
    """An instance attribute: a dataclass field, or set as ``self.name =`` (alone or in a tuple of ``self.``
    targets) in the class or a base."""
    if is_dataclass(cls) and name in {f.name for f in fields(cls)}:
        return True
    return any(re.search(rf"\bself\.{re.escape(name)}\s*(,\s*self\.\w+\s*)*=", inspect.getsource(base))
               for base in cls.__mro__ if base.__module__.startswith("vlmm"))


def test_the_notation_page_covers_the_symbols_and_equations():
    text = NOTATION.read_text()
    for symbol in [r"\Sigma", "Q", r"\tau", r"\gamma", r"\pi", "N", r"\varepsilon", r"\varnothing", r"\Delta H",
                   r"\hat P(w)", r"\hat P(a \mid w)", r"\mathbf{C}_t", r"\dot{\mathbf{C}}_t", r"\mathbf{F}_t",
                   r"\lambda", r"\mathbf{p}_i", "E_T", "T", r"\delta_r", r"\mathbf{k}_i", r"\alpha_{ij}",
                   r"\mathcal{M}_k", r"\theta", r"\kappa", r"\xi"]:
        assert f"${symbol}" in text or f"{symbol}$" in text, f"the notation page has no row for {symbol}"
    equations = {int(cells[0]) for cells in notation_rows() if cells[0].isdigit()}
    assert set(IMPLEMENTED) <= equations


def test_every_library_name_on_the_notation_page_exists():
    names = library_names()
    assert len(names) > 30
    for name in names:
        resolve(name)


def test_the_name_check_rejects_a_missing_name():
    with pytest.raises(AttributeError):
        resolve("VLMM.no_such_attribute_")
    with pytest.raises(AttributeError):
        resolve("vlmm.structured.no_such_function")
    assert resolve("VLMM.start_probs_") is vlmm.VLMM and resolve("vlmm.counting.delta_h")
