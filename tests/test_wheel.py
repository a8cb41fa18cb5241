"""The wheel built from this checkout works on its own: installed (not editable) into a
brand-new virtual environment, ``import ospace_lib`` comes from that environment, the
pretrained detectors' files are in it, and the pretrained detector splits two obvious
pairs.

Nothing is written into the checkout: the build runs on a copy of what it reads, in a
temporary folder, so setuptools' ``build/`` and ``ospace_lib.egg-info`` land there.

The new venv does not install torch and the other heavy dependencies again: a ``.pth``
file in its site-packages appends the site-packages of the venv running this test. A
path added by a ``.pth`` file is not a site dir, so the ``.pth`` files in there (the
editable install's finder among them) are not run and the checkout stays invisible; the
script below checks that anyway, module by module.
"""

import json
import os
import shutil
import subprocess
import sys
import sysconfig
from pathlib import Path

from ospace_lib import _compiled

ROOT = Path(__file__).resolve().parents[1]
SUBPACKAGES = ["baselines", "beyond", "experiments", "room"]

# What the setuptools build reads: pyproject.toml, the readme it names, the package.
# Any of the optional files a later build might use are taken along when they exist.
BUILD_INPUTS = ["pyproject.toml", "README.md", "ospace_lib"]
OPTIONAL_BUILD_INPUTS = ["setup.py", "setup.cfg", "MANIFEST.in", "LICENSE", "LICENSE.txt", "LICENSE.md"]
NOT_COPIED = shutil.ignore_patterns("__pycache__", "*.pyc", ".ipynb_checkpoints", "*.egg-info")

# Run inside the new venv, from a folder outside the checkout, with `python -I` (no
# current folder on sys.path, no PYTHON* variables, no user site). Prints one JSON line.
IN_VENV = r"""
import importlib.resources, json, math, sys
import ospace_lib
import ospace_lib._compiled

xy = [[0.0, 0.0], [1.2, 0.0], [10.0, 0.0], [11.2, 0.0]]
yaw = [0.0, math.pi, 0.0, math.pi]
api = "ospace_lib.pretrained"
groups = ospace_lib.pretrained().predict(xy, yaw).groups

data = importlib.resources.files("ospace_lib").joinpath("pretrained")
print(json.dumps({
    "api": api,
    "groups": [[int(i) for i in g] for g in groups],
    "data_files": sorted(p.name for p in data.iterdir() if p.is_file()),
    "compiled": ospace_lib._compiled.available(),
    # where each ospace_lib module came from (a namespace package has a path, no file)
    "modules": {name: [m.__file__] if getattr(m, "__file__", None) else list(getattr(m, "__path__", []))
                for name, m in sys.modules.items() if name == "ospace_lib" or name.startswith("ospace_lib.")},
    "sys_path": sys.path,
}))
"""


def _env():
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "PYTHONHOME", "PYTHONSTARTUP")}
    env["PYTHONNOUSERSITE"] = "1"
    env["PIP_NO_INPUT"] = "1"
    return env


def _run(cmd, cwd, timeout):
    proc = subprocess.run([str(c) for c in cmd], cwd=cwd, env=_env(), capture_output=True, text=True,
                          timeout=timeout)
    assert proc.returncode == 0, f"{' '.join(map(str, cmd))} failed ({proc.returncode}):\n{proc.stdout}\n{proc.stderr}"
    return proc.stdout


def _build_wheel(tmp: Path) -> Path:
    src = tmp / "src"
    src.mkdir()
    for name in BUILD_INPUTS + [n for n in OPTIONAL_BUILD_INPUTS if (ROOT / n).exists()]:
        if (ROOT / name).is_dir():
            shutil.copytree(ROOT / name, src / name, ignore=NOT_COPIED)
        else:
            shutil.copy2(ROOT / name, src / name)
    dist = tmp / "dist"
    _run([sys.executable, "-m", "pip", "wheel", "--no-deps", "--no-build-isolation", "--no-index",
          "--wheel-dir", dist, src], cwd=tmp, timeout=300)
    (wheel,) = dist.glob("ospace_lib-*.whl")
    return wheel, src


def _site_packages(python) -> Path:
    out = _run([python, "-I", "-c", "import sysconfig; print(sysconfig.get_paths()['purelib'])"], cwd=python.parent,
               timeout=60)
    return Path(out.strip())


def test_wheel_installs_and_predicts_outside_the_checkout(tmp_path):
    wheel, src = _build_wheel(tmp_path)

    venv = tmp_path / "venv"
    _run([sys.executable, "-m", "venv", "--without-pip", venv], cwd=tmp_path, timeout=120)
    python = venv / "bin" / "python"
    # The running venv's pip installs into the new one; nothing is on the new venv's path
    # yet, so pip sees no ospace_lib there and installs the wheel's files for real.
    _run([sys.executable, "-m", "pip", "--python", python, "install", "--no-deps", "--no-index", wheel],
         cwd=tmp_path, timeout=300)
    site = _site_packages(python)
    assert (site / "ospace_lib" / "__init__.py").is_file(), "the wheel did not install ospace_lib"
    assert not any(site.glob("__editable__*")), "the new venv holds an editable install"
    # Every module of the source went in, the subpackages among them.
    def modules(package):
        return sorted(str(p.relative_to(package)) for p in package.rglob("*.py") if "__pycache__" not in p.parts)
    assert modules(site / "ospace_lib") == modules(src / "ospace_lib")
    for sub in SUBPACKAGES:
        assert (site / "ospace_lib" / sub / "__init__.py").is_file(), f"ospace_lib.{sub} is not in the wheel"

    # Only now make torch & co. visible: the running venv's site-packages as plain paths.
    heavy = list(dict.fromkeys(sysconfig.get_paths()[k] for k in ("purelib", "platlib")))
    (site / "_ospace_test_heavy_deps.pth").write_text("".join(p + "\n" for p in heavy))

    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    out = _run([python, "-I", "-c", IN_VENV], cwd=elsewhere, timeout=600)
    report = json.loads(out.strip().splitlines()[-1])

    # Imported from the new venv's site-packages, every module of it, never the checkout.
    assert report["modules"], report
    for name, paths in report["modules"].items():
        assert paths, f"{name}: no file, no path"
        for path in map(Path, paths):
            assert path.resolve().is_relative_to(site.resolve()), f"{name} imported from {path}, not from {site}"
            assert not path.resolve().is_relative_to(ROOT), f"{name} imported from the checkout: {path}"
    assert str(ROOT) not in report["sys_path"] and "" not in report["sys_path"], report["sys_path"]

    # The package data: every file of pretrained/ but Python files (of the copy built,
    # which is the checkout's as it was when the test began).
    expected = sorted(p.name for p in (src / "ospace_lib" / "pretrained").iterdir()
                      if p.is_file() and not p.name.startswith(".") and p.suffix not in (".py", ".pyc"))
    assert expected, "no pretrained files in the checkout"
    assert report["data_files"] == expected

    assert sorted(sorted(g) for g in report["groups"]) == [[0, 1], [2, 3]], report
    # the C inner loops went into the wheel wherever a compiler built them for the checkout
    assert report["compiled"] == _compiled.available(), report
