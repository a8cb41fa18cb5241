"""Time each lesson's execution, as a student's kernel (and strict nbval) runs it.

Usage: ``python benchmarks/bench_lessons.py [--nbval] [NOTEBOOK ...]``

Each notebook of ``notebooks/`` (or those named) is executed top to bottom in a fresh
kernel from ``notebooks/`` with nbclient, outputs discarded (the files are not touched), in
pipeline order, so lesson 07 finds the network lesson 06 saves. The table gives the wall
time of each; the budget is 60 s a lesson and 6 minutes for the whole nbval suite.
``--nbval`` also times ``pytest --nbval --nbval-current-env notebooks/`` itself. Exits 1 when a
lesson or the suite is over budget. Timings are of the machine as it is: on a shared 2-core
machine, other work inflates them.
"""

from __future__ import annotations

import os
import resource
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
NOTEBOOKS = ROOT / "notebooks"
_shared = ROOT.parent / "shared" / "datasets"
if not os.environ.get("OSPACE_DATA") and _shared.is_dir():
    os.environ["OSPACE_DATA"] = str(_shared)
os.environ.setdefault("PYTHONHASHSEED", "0")
os.environ.setdefault("MPLBACKEND", "Agg")
os.environ.setdefault("OMP_NUM_THREADS", "2")

LESSON_BUDGET_S = 60.0
SUITE_BUDGET_S = 360.0


def _children_cpu() -> float:
    r = resource.getrusage(resource.RUSAGE_CHILDREN)
    return r.ru_utime + r.ru_stime


def run_notebook(path: Path) -> tuple[float, float]:
    """Execute one notebook in a fresh kernel (from notebooks/); returns the wall time and the
    kernel's CPU time (user + system, all its threads) in seconds. The CPU time hardly depends
    on what else the machine runs; the wall time does."""
    import nbformat
    from nbclient import NotebookClient

    nb = nbformat.read(path, as_version=4)
    client = NotebookClient(nb, timeout=600, kernel_name="python3", resources={"metadata": {"path": str(NOTEBOOKS)}})
    cpu, t = _children_cpu(), time.perf_counter()
    client.execute()            # shuts the kernel down and reaps it, so its CPU time is counted
    return time.perf_counter() - t, _children_cpu() - cpu


def main(argv=None) -> int:
    import argparse

    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("names", nargs="*", help="lessons to run (default: every one), e.g. 07_decoding_groups")
    ap.add_argument("--nbval", action="store_true", help="then run pytest --nbval over the notebooks too")
    args = ap.parse_args(sys.argv[1:] if argv is None else argv)
    with_nbval, names = args.nbval, args.names
    paths = [NOTEBOOKS / (n if n.endswith(".ipynb") else n + ".ipynb") for n in names] if names \
        else sorted(NOTEBOOKS.glob("[0-9][0-9]_*.ipynb"))
    print(f"| lesson | wall s | kernel CPU s |   (budget {LESSON_BUDGET_S:.0f} s of wall time a lesson)")
    print("|---|---|---|")
    times, cpus = {}, {}
    for p in paths:
        times[p.stem], cpus[p.stem] = run_notebook(p)
        flag = "" if times[p.stem] <= LESSON_BUDGET_S else " (over)"
        print(f"| {p.stem} | {times[p.stem]:.1f}{flag} | {cpus[p.stem]:.1f} |", flush=True)
    total = sum(times.values())
    print(f"| all lessons, one after another | {total:.1f} | {sum(cpus.values()):.1f} |")
    print(f"machine load (1 / 5 / 15 min): {' / '.join(f'{v:.1f}' for v in os.getloadavg())} on {os.cpu_count()} cores")
    over = [n for n, t in times.items() if t > LESSON_BUDGET_S]
    if with_nbval:
        t = time.perf_counter()
        r = subprocess.run([sys.executable, "-m", "pytest", "--nbval", "--nbval-current-env", "-q", "-p", "no:cacheprovider",
                            str(NOTEBOOKS)], cwd=ROOT)
        suite = time.perf_counter() - t
        print(f"pytest --nbval notebooks/: {suite:.1f} s (budget {SUITE_BUDGET_S:.0f} s, exit {r.returncode})")
        if suite > SUITE_BUDGET_S or r.returncode:
            over.append("the nbval suite")
    if over:
        print("over budget:", ", ".join(over))
        return 1
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
