"""The import graph of the vlmm package: who imports whom, checked and drawn.

``python tools/imports.py`` prints the graph in layers, from the modules that
import nothing of vlmm up to the study's scripts, as Mermaid text (the site's
library page and the README's layout section show it). ``check()`` is what
tests/test_layout.py asserts: the library (``vlmm/`` outside ``vlmm/study/``)
never imports the study, and no chain of imports, counting those made inside
functions (lazy imports), leads back to where it started.
"""
import ast
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
PACKAGE = ROOT / "vlmm"


def module_name(path):
    parts = list(path.relative_to(ROOT).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts = parts[:-1]
    return ".".join(parts)


def _resolve(node, name, is_package):
    """The absolute module names an import statement in module ``name`` refers to."""
    if isinstance(node, ast.Import):
        return [a.name for a in node.names]
    package = name if is_package else name.rpartition(".")[0]
    base = package.split(".")
    if node.level:
        base = base[:len(base) - node.level + 1]
    target = ".".join(base + ([node.module] if node.module else [])) if node.level else node.module
    # ``from pkg import sub`` imports the submodule pkg.sub when there is one.
    return [target] + [f"{target}.{a.name}" for a in node.names]


def graph():
    """{module: set of vlmm modules it imports (at the top or inside a function)}."""
    files = {module_name(p): p for p in sorted(PACKAGE.rglob("*.py"))}
    edges = {}
    for name, path in files.items():
        tree = ast.parse(path.read_text(encoding="utf-8"))
        found = set()
        for node in ast.walk(tree):
            if isinstance(node, (ast.Import, ast.ImportFrom)):
                found |= {t for t in _resolve(node, name, path.name == "__init__.py") if t in files}
        found.discard(name)
        # A package's own __init__ is not an edge of its submodules (Python runs it first anyway).
        edges[name] = {t for t in found if not name.startswith(t + ".")}
    return edges


def is_library(name):
    return not (name == "vlmm.study" or name.startswith("vlmm.study."))


def cycles(edges):
    """Every import cycle, as a list of modules (empty: none)."""
    out, state = [], {}

    def visit(node, stack):
        state[node] = 1
        stack.append(node)
        for nxt in sorted(edges.get(node, ())):
            if state.get(nxt) == 1:
                out.append(stack[stack.index(nxt):] + [nxt])
            elif nxt not in state:
                visit(nxt, stack)
        stack.pop()
        state[node] = 2

    for node in sorted(edges):
        if node not in state:
            visit(node, [])
    return out


def check():
    """Problems with the layout: the library importing the study, and import cycles (empty: none)."""
    edges = graph()
    problems = [f"{a} (library) imports {b} (study)" for a, bs in sorted(edges.items()) if is_library(a)
                for b in sorted(bs) if not is_library(b)]
    problems += ["import cycle: " + " -> ".join(c) for c in cycles(edges)]
    return problems


def short_name(name):
    """A module's name without the package prefix (a package's own file: ``study/__init__``)."""
    if name == "vlmm":
        return "__init__"
    path = PACKAGE.parent / (name.replace(".", "/") + "/__init__.py")
    rest = name.removeprefix("vlmm.")
    return rest.replace(".", "/") + "/__init__" if path.exists() else rest


def layers(edges):
    """Modules by layer: 0 imports no vlmm module, layer k imports only layers below k."""
    level = {}

    def depth(node):
        if node not in level:
            level[node] = 1 + max((depth(n) for n in edges[node]), default=-1)
        return level[node]

    for node in edges:
        depth(node)
    out = {}
    for node, k in level.items():
        out.setdefault(k, []).append(node)
    return {k: sorted(v) for k, v in sorted(out.items())}


def mermaid(edges):
    """The graph as Mermaid text: the library and the study as two boxes, edges between modules."""
    short = {n: short_name(n) for n in edges}
    ident = {n: short[n].replace(".", "_").replace("/", "_") for n in edges}
    lines = ["flowchart BT"]
    for title, members in (("library: vlmm", [n for n in edges if is_library(n)]),
                           ("study: vlmm.study", [n for n in edges if not is_library(n)])):
        lines.append(f'  subgraph {title.split(":")[0]}["{title}"]')
        lines += [f'    {ident[n]}["{short[n]}"]' for n in sorted(members)]
        lines.append("  end")
    lines += [f"  {ident[a]} --> {ident[b]}" for a in sorted(edges) for b in sorted(edges[a])
              if a not in ("vlmm", "vlmm.study")]
    return "\n".join(lines)


def main():
    edges = graph()
    for k, names in layers(edges).items():
        print(f"layer {k}: " + ", ".join(short_name(n) for n in names))
    problems = check()
    print("\n".join(problems) if problems else "no import of the study from the library, no import cycle")
    if "--mermaid" in sys.argv:
        print(mermaid(edges))
    return 1 if problems else 0


if __name__ == "__main__":
    sys.exit(main())
