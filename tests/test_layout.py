"""The house shows its plan: no import circles, and the paper's pipeline never reaches
into the beyond-the-paper detectors or the experiments."""

import ast
from pathlib import Path

PKG = Path(__file__).resolve().parents[1] / "ospace_lib"
#: the paper's pipeline and the shared pieces below it
PAPER = ("validation", "datasets", "metrics", "reference", "groups", "detection", "checkpoint", "features",
         "ospace", "augment", "model", "train", "decode", "detector", "room")


def _graph() -> dict:
    """module -> the library modules it imports anywhere (top level or inside functions)."""
    mods = {}
    for p in PKG.rglob("*.py"):
        parts = p.relative_to(PKG.parent).with_suffix("").parts
        mods[".".join(parts[:-1] if parts[-1] == "__init__" else parts)] = p
    graph = {}
    for name, p in mods.items():
        pkg = name if p.name == "__init__.py" else name.rsplit(".", 1)[0]
        deps = set()
        for node in ast.walk(ast.parse(p.read_text())):
            if isinstance(node, ast.ImportFrom) and node.level:
                base = pkg.split(".")[: len(pkg.split(".")) - node.level + 1]
                target = ".".join(base + ([node.module] if node.module else []))
                deps |= {t for t in [target] + [f"{target}.{a.name}" for a in node.names] if t in mods}
            elif isinstance(node, ast.Import):
                deps |= {a.name for a in node.names if a.name in mods}
        graph[name] = deps - {name}
    return graph


def test_no_import_circles():
    graph = _graph()
    assert len(graph) > 20
    state, cycles = {}, []

    def visit(n, path):
        state[n] = "open"
        for d in sorted(graph[n]):
            if d == "ospace_lib":          # the package's own __init__ re-exports; importing it is not a use
                continue
            if state.get(d) == "open":
                cycles.append(path[path.index(d):] + [d])
            elif d not in state:
                visit(d, path + [d])
        state[n] = "done"

    for n in sorted(graph):
        if n not in state:
            visit(n, [n])
    assert cycles == []


def test_the_papers_pipeline_does_not_import_beyond_or_experiments():
    graph = _graph()
    for mod in PAPER:
        for name in [m for m in graph if m == f"ospace_lib.{mod}" or m.startswith(f"ospace_lib.{mod}.")]:
            bad = {d for d in graph[name] if d.startswith(("ospace_lib.beyond", "ospace_lib.experiments"))}
            assert not bad, (name, bad)
