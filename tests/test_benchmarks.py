"""The benchmark scripts still fit the library they measure.

The scripts in ``benchmarks/`` take minutes each, so no test runs them; but most import
what they use inside ``main()``, so a renamed or removed library name breaks a script
without any import at collection time noticing. These checks read every script's syntax
tree and resolve each name it takes from ``ospace_lib`` (or from the benchmarks' own
helper modules): every ``from X import a`` and every ``alias.a`` where ``alias`` names an
imported ``ospace_lib`` module.
"""

import ast
import importlib
import sys
from pathlib import Path

import pytest

BENCHMARKS = Path(__file__).resolve().parents[1] / "benchmarks"
SCRIPTS = sorted(BENCHMARKS.glob("*.py"))
HELPERS = {p.stem for p in SCRIPTS if p.stem.startswith("_")}


def _ours(module: str | None) -> bool:
    return bool(module) and (module == "ospace_lib" or module.startswith("ospace_lib.") or module in HELPERS)


def _resolve(module, name):
    """The object ``module.name``, or a submodule of that name; ``None`` when neither exists."""
    if hasattr(module, name):
        return getattr(module, name)
    try:
        return importlib.import_module(f"{module.__name__}.{name}")
    except ImportError:
        return None


def missing_names(path: Path) -> list[str]:
    """The names a benchmark script takes from ``ospace_lib`` that do not exist."""
    if str(BENCHMARKS) not in sys.path:
        sys.path.insert(0, str(BENCHMARKS))
    tree = ast.parse(path.read_text(), filename=str(path))
    modules, missing = {}, []
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom) and _ours(node.module):
            mod = importlib.import_module(node.module)
            for a in node.names:
                obj = _resolve(mod, a.name)
                if obj is None:
                    missing.append(f"{node.module}.{a.name}")
                elif isinstance(obj, type(mod)):
                    modules[a.asname or a.name] = obj
        elif isinstance(node, ast.Import):
            for a in node.names:
                if _ours(a.name):
                    mod = importlib.import_module(a.name)
                    if a.asname:
                        modules[a.asname] = mod
    for node in ast.walk(tree):
        if (isinstance(node, ast.Attribute) and isinstance(node.value, ast.Name)
                and node.value.id in modules and _resolve(modules[node.value.id], node.attr) is None):
            missing.append(f"{modules[node.value.id].__name__}.{node.attr}")
    return sorted(set(missing))


def test_every_script_is_checked():
    assert len(SCRIPTS) >= 20 and HELPERS == {"_folds", "_invariance", "_timing"}


@pytest.mark.parametrize("path", SCRIPTS, ids=lambda p: p.name)
def test_benchmark_names_exist(path):
    assert missing_names(path) == [], f"{path.name} uses names the library no longer has"


@pytest.mark.parametrize("path", [p for p in SCRIPTS if p.stem not in HELPERS], ids=lambda p: p.name)
def test_benchmark_help_prints_usage_without_running(path):
    """``--help`` answers with the usage and runs nothing: each script parses its arguments
    with argparse before any work (four once ran the whole benchmark on ``--help``)."""
    import subprocess

    r = subprocess.run([sys.executable, str(path), "--help"], capture_output=True, text=True, timeout=120,
                       cwd=BENCHMARKS)
    assert r.returncode == 0 and r.stdout.startswith("usage:"), (path.name, r.stdout[:200], r.stderr[-300:])


def test_a_missing_name_is_found(tmp_path):
    script = tmp_path / "broken.py"
    script.write_text(
        "def main():\n"
        "    from ospace_lib.beyond.affinity import pair_features, no_such_function\n"
        "    from ospace_lib.experiments import beyond as B\n"
        "    return B._pooled, B._no_such_helper\n")
    assert missing_names(script) == ["ospace_lib.beyond.affinity.no_such_function",
                                     "ospace_lib.experiments.beyond._no_such_helper"]
