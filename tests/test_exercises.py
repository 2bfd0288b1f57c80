"""The course material: every chapter's exercises, their checked solutions, and the sliders' stored output.

Running the solutions is strict nbval's job (they are notebooks like the
chapters); these tests check, without a kernel, that the material is wired
together: each chapter 00-06 and 10 ends with its exercises and links its solution
notebook, each core chapter (00-06) has an exercise in which the student
implements a piece of the method, checked by :mod:`vlmm.course`, each
solution checks its answers with asserts on computed values and has stored
outputs for nbval to compare, and none of them stores a widget (whose repr
and model id change from run to run).
"""
import ast
import inspect
import re

import nbformat
import pytest

from vlmm.study.paths import ROOT

NOTEBOOKS = ROOT / "notebooks"
CHAPTERS = sorted([*NOTEBOOKS.glob("0[0-6]-*.ipynb"), *NOTEBOOKS.glob("10-*.ipynb")])
WIDGET = "application/vnd.jupyter.widget-view+json"


def read(path):
    nb = nbformat.read(path, as_version=4)
    nbformat.validate(nb)
    return nb


def markdown(nb):
    return ["".join(c.source) for c in nb.cells if c.cell_type == "markdown"]


def test_every_teaching_chapter_has_exercises():
    assert [p.name[:2] for p in CHAPTERS] == ["00", "01", "02", "03", "04", "05", "06", "10"]


@pytest.mark.parametrize("chapter", CHAPTERS, ids=lambda p: p.stem)
def test_chapter_ends_with_exercises_after_its_departures(chapter):
    text = markdown(read(chapter))
    departures = [i for i, t in enumerate(text) if t.startswith("## Departures from the paper")]
    assert departures, "the chapter has no 'Departures from the paper' section"
    exercises = text[-1]
    assert exercises.startswith("## Exercises") and departures[-1] < len(text) - 1
    items = re.findall(r"^(\d+)\. \*\*", exercises, flags=re.MULTILINE)
    assert 2 <= len(items) <= 5 and items == [str(i + 1) for i in range(len(items))]


def code(nb):
    return ["".join(c.source) for c in nb.cells if c.cell_type == "code"]


@pytest.mark.parametrize("chapter", [p for p in CHAPTERS if p.name < "07"], ids=lambda p: p.stem)
def test_core_chapter_has_a_graded_exercise_its_solution_passes(chapter):
    """An "Implement it" exercise: a skeleton to fill in, its checker called safely, the solution checked by it."""
    from vlmm import course
    nb = read(chapter)
    checker = re.search(r"^\d+\. \*\*Implement it: .*?`(check_\w+)\((\w+)\)`", markdown(nb)[-1],
                        re.MULTILINE | re.DOTALL)
    assert checker, "the exercises have no 'Implement it' item naming its checker"
    check, function = checker.groups()
    assert check in course.__all__
    cells = code(nb)
    skeleton = [c for c in cells if f"def {function}(" in c]
    assert len(skeleton) == 1 and "raise NotImplementedError" in skeleton[0]
    assert f"from vlmm.course import {check}" in skeleton[0]
    call = [c for c in cells if f"{check}({function})" in c]
    assert call and "except NotImplementedError:" in call[0], "the chapter's call of the checker must not fail"
    solution = read(NOTEBOOKS / "solutions" / f"{chapter.stem}-solutions.ipynb")
    answer = [c for c in solution.cells if c.cell_type == "code" and f"{check}({function})" in c.source]
    assert len(answer) == 1 and f"def {function}(" in answer[0].source
    printed = "".join(o.get("text", "") for o in answer[0].outputs)
    assert f"{function}: all 20 hidden cases pass." in printed, "execute the solution: its checker must pass"


@pytest.mark.parametrize("chapter", CHAPTERS, ids=lambda p: p.stem)
def test_chapter_links_its_solutions_and_they_link_back(chapter):
    solution = NOTEBOOKS / "solutions" / f"{chapter.stem}-solutions.ipynb"
    assert f"(solutions/{solution.name})" in markdown(read(chapter))[-1]
    assert solution.exists()
    assert f"(../{chapter.name})" in markdown(read(solution))[0]


@pytest.mark.parametrize("solution", sorted((NOTEBOOKS / "solutions").glob("*.ipynb")), ids=lambda p: p.stem)
def test_solution_asserts_its_answers_and_stores_outputs(solution):
    nb = read(solution)
    assert nb.metadata.kernelspec.name == "python3"
    code = [c for c in nb.cells if c.cell_type == "code"]
    assert sum("assert " in "".join(c.source) for c in code) >= 2
    # A code cell without an execution count is not compared by nbval.
    assert all(c.execution_count is not None for c in code), "execute it top to bottom in place"
    assert all(o.output_type != "error" for c in code for o in c.outputs)


@pytest.mark.parametrize("path", CHAPTERS + sorted(NOTEBOOKS.glob("solutions/*.ipynb")), ids=lambda p: p.stem)
def test_no_notebook_stores_a_widget(path):
    outputs = [o for c in read(path).cells if c.cell_type == "code" for o in c.outputs]
    assert not any(WIDGET in o.get("data", {}) for o in outputs)


CALL = re.compile(r"(?<![\w.])([A-Za-z_]\w*(?:\.\w+)*)\(")


def imported_names(nb):
    """What the chapter's import statements bind (the statements alone are run, nothing else)."""
    statements = [node for c in nb.cells if c.cell_type == "code"
                  for node in ast.parse("\n".join(line for line in "".join(c.source).splitlines()
                                                  if not line.startswith(("%", "!")))).body
                  if isinstance(node, (ast.Import, ast.ImportFrom))]
    scope = {}
    exec(compile(ast.Module(body=statements, type_ignores=[]), "imports", "exec"), scope)
    return scope


def bad_calls(text, scope):
    """Calls in the text's code spans that name a missing attribute, or a module, of an imported name."""
    bad = []
    for span in re.findall(r"`([^`]+)`", text):
        for name in CALL.findall(span):
            head, *rest = name.split(".")
            if head not in scope:
                continue  # a variable of the chapter (model.log_loss): running the solutions checks those
            obj = scope[head]
            for part in rest:
                obj = getattr(obj, part, None)
            if obj is None or inspect.ismodule(obj) or not callable(obj):
                bad.append(f"`{span}`: {name}")
    return bad


def unimported_calls(text, scope):
    """Calls in the text's code spans of a name vlmm exports that the chapter never imports (a NameError)."""
    import vlmm
    return [f"`{span}`: {name}" for span in re.findall(r"`([^`]+)`", text) for name in CALL.findall(span)
            if name.split(".")[0] in vlmm.__all__ and name.split(".")[0] not in scope]


@pytest.mark.parametrize("chapter", CHAPTERS, ids=lambda p: p.stem)
def test_every_call_an_exercise_names_exists(chapter):
    nb = read(chapter)
    scope = imported_names(nb)
    assert not bad_calls(markdown(nb)[-1], scope)
    defined = {node.name for c in code(nb)
               for node in ast.walk(ast.parse("\n".join(line for line in c.splitlines()
                                                        if not line.startswith(("%", "!")))))
               if isinstance(node, ast.FunctionDef)}
    assert not unimported_calls(markdown(nb)[-1], scope.keys() | defined)


def test_a_call_of_a_name_the_chapter_does_not_import_is_caught():
    text = "(or a new cell with `VLMM(20, eps).fit(tokens, n_symbols=71)`, `PrototypeVLMM(max_memory=5)`)"
    assert unimported_calls(text, {"PrototypeVLMM": object}) == ["`VLMM(20, eps).fit(tokens, n_symbols=71)`: VLMM"]


def test_a_call_of_a_module_or_a_missing_function_is_caught():
    from vlmm.study.plotting import explore
    text = "(or `explore(n_prototypes=30)`, `explore.prototype(lam=1)`; `explore.prototypes(ds, lam=1)`)"
    assert bad_calls(text, {"explore": explore}) == ["`explore(n_prototypes=30)`: explore",
                                                     "`explore.prototype(lam=1)`: explore.prototype"]
