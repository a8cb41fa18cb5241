"""The workbook as a course: exercises in nbgrader's conventions, and the student release.

An exercise is two code cells of a lesson notebook:

* a **solution cell**: the student's function, whose body holds the teacher's solution
  between ``### BEGIN SOLUTION`` and ``### END SOLUTION`` lines; its metadata is
  nbgrader's ``{"nbgrader": {"solution": true, "grade_id": "ex04-centres", ...}}``;
* a **check cell** right after it (``{"nbgrader": {"grade": true, "locked": true,
  "grade_id": "ex04-centres-check", ...}}``): asserts that compare the student's function
  with the library's on real data and on edge cases, each saying what is wrong. Lines
  between ``### BEGIN HIDDEN TESTS`` and ``### END HIDDEN TESTS`` are left out of the
  release (nbgrader's convention; the lessons keep every test visible so that a student
  always learns why a check fails).

The source notebooks keep the solutions, so they run, and pass strict nbval, as they are.
:func:`release` writes the student version: every solution region becomes nbgrader's stub,
``# YOUR CODE HERE`` and ``raise NotImplementedError()`` at the region's indentation, and
every output is cleared (an output could give an answer away). nbgrader itself is not
needed; a notebook released here opens in nbgrader too, because the markers and the
metadata are its own.

``make student`` runs ``python -m ospace_lib.course notebooks student`` (the folder
``student/`` is git-ignored). ``tests/test_course.py`` builds the release and runs each
exercise's solution cell and check cell: the check must pass on the solution and fail on the
stub, so a check that cannot fail is caught.
"""

from __future__ import annotations

import copy
import json
import re
import shutil
import sys
from dataclasses import dataclass
from pathlib import Path

__all__ = ["BEGIN", "END", "BEGIN_HIDDEN", "END_HIDDEN", "STUB", "Exercise", "stub_source", "exercises",
           "release_notebook", "release", "coalesce_streams", "link_names", "stage_book", "build_book", "main"]

BEGIN = "### BEGIN SOLUTION"
END = "### END SOLUTION"
BEGIN_HIDDEN = "### BEGIN HIDDEN TESTS"
END_HIDDEN = "### END HIDDEN TESTS"
#: nbgrader's stub for code: what replaces a solution region in the release.
STUB = ("# YOUR CODE HERE", "raise NotImplementedError()")


class CourseError(ValueError):
    """A malformed exercise: unbalanced markers, a check without its solution, ..."""


def _source(cell) -> str:
    s = cell.get("source", "")
    return "".join(s) if isinstance(s, list) else s


def _meta(cell) -> dict:
    return cell.get("metadata", {}).get("nbgrader", {})


def _strip_region(src: str, begin: str, end: str, stub, where: str) -> str:
    """Replace every ``begin`` ... ``end`` region of ``src`` (marker lines included) by
    ``stub`` lines indented as the ``begin`` line (nothing when ``stub`` is empty)."""
    out, inside, indent = [], False, ""
    for line in src.splitlines(keepends=True):
        s = line.strip()
        if s == begin:
            if inside:
                raise CourseError(f"{where}: {begin!r} inside another region")
            inside = True
            indent = line[: len(line) - len(line.lstrip())]
            out += [indent + t + "\n" for t in stub]
        elif s == end:
            if not inside:
                raise CourseError(f"{where}: {end!r} without {begin!r}")
            inside = False
        elif not inside:
            out.append(line)
    if inside:
        raise CourseError(f"{where}: {begin!r} without {end!r}")
    text = "".join(out)
    return text if src.endswith("\n") else text.rstrip("\n")


def stub_source(src: str, where: str = "cell") -> str:
    """A solution cell's source as the student gets it: each solution region replaced by
    :data:`STUB` at the region's indentation; hidden tests removed."""
    src = _strip_region(src, BEGIN, END, STUB, where)
    return _strip_region(src, BEGIN_HIDDEN, END_HIDDEN, (), where)


@dataclass(frozen=True)
class Exercise:
    """One exercise of a notebook: its id, the solution cell's source (with the solution)
    and the check cell's source, and their cell indices."""

    notebook: str
    grade_id: str
    solution: str
    check: str
    solution_index: int
    check_index: int

    @property
    def stub(self) -> str:
        return stub_source(self.solution, f"{self.notebook} {self.grade_id}")

    @property
    def released_check(self) -> str:
        return stub_source(self.check, f"{self.notebook} {self.grade_id}-check")


def exercises(nb, name: str = "notebook") -> list[Exercise]:
    """The exercises of a notebook (a dict as nbformat's JSON, or a path), in order.

    Every solution cell must have a BEGIN / END SOLUTION region and be followed by its check
    cell (``grade_id`` + ``-check``); a check cell without a solution before it is an error.
    """
    if not isinstance(nb, dict):
        name = Path(nb).name
        nb = json.loads(Path(nb).read_text())
    cells = nb["cells"]
    out, ids = [], set()
    for k, c in enumerate(cells):
        m = _meta(c)
        if c["cell_type"] != "code" or not m:
            continue
        gid = m.get("grade_id", "")
        if m.get("solution"):
            src = _source(c)
            if BEGIN not in src or END not in src:
                raise CourseError(f"{name}: solution cell {gid!r} (cell {k}) has no {BEGIN!r} ... {END!r} region")
            if gid in ids:
                raise CourseError(f"{name}: two exercises named {gid!r}")
            ids.add(gid)
            nxt = cells[k + 1] if k + 1 < len(cells) else None
            if nxt is None or _meta(nxt).get("grade_id") != gid + "-check":
                raise CourseError(f"{name}: solution cell {gid!r} (cell {k}) is not followed by its check cell "
                                  f"{gid + '-check'!r}")
            out.append(Exercise(name, gid, src, _source(nxt), k, k + 1))
        elif m.get("grade"):
            prev = _meta(cells[k - 1]) if k else {}
            if not (prev.get("solution") and gid == prev.get("grade_id", "") + "-check"):
                raise CourseError(f"{name}: check cell {gid!r} (cell {k}) does not follow its solution cell")
    return out


def release_notebook(nb: dict, name: str = "notebook") -> dict:
    """The student version of one notebook (a new dict): stubs for solutions, hidden tests
    removed, every output, execution count and the teacher's run times cleared."""
    exercises(nb, name)  # refuse malformed exercises before writing anything
    nb = copy.deepcopy(nb)
    for k, c in enumerate(nb["cells"]):
        if c["cell_type"] != "code":
            continue
        src = _source(c)
        if BEGIN in src or BEGIN_HIDDEN in src:
            c["source"] = stub_source(src, f"{name} cell {k}")
        c["outputs"] = []
        c["execution_count"] = None
        c.get("metadata", {}).pop("execution", None)    # when the teacher's kernel ran it
    return nb


#: The file that marks a folder as a student release (and so safe to replace by the next one).
RELEASE_MARK = ".ospace-student-release"


def release(source: Path | str, dest: Path | str) -> list[Path]:
    """Write the student release of every ``*.ipynb`` in ``source`` into ``dest``, with
    the other files beside them that the lessons read (a saved network, say); returns the
    written notebooks.

    ``dest`` is made anew. It may be an earlier release (it holds :data:`RELEASE_MARK`),
    which is replaced, or a new or empty folder; anything else, and any folder that holds
    ``source``, is refused, so that a mistyped destination never deletes a checkout.
    """
    source, dest = Path(source), Path(dest)
    notebooks = sorted(source.glob("*.ipynb"))
    if not notebooks:
        raise CourseError(f"{source}: no notebooks to release")
    if dest.resolve() == source.resolve() or dest.resolve() in source.resolve().parents:
        raise CourseError(f"{dest}: the release must not overwrite the source notebooks or a folder that holds them")
    if dest.exists():
        # an earlier release: its mark, or (one written before the mark) every lesson and no repository
        earlier = dest.is_dir() and ((dest / RELEASE_MARK).is_file() or (
            all((dest / p.name).is_file() for p in notebooks) and not (dest / ".git").exists()))
        if not dest.is_dir() or (any(dest.iterdir()) and not earlier):
            raise CourseError(f"{dest}: exists and is not an earlier student release (it has no {RELEASE_MARK}); "
                              "choose a new folder, or remove this one yourself")
        shutil.rmtree(dest)
    dest.mkdir(parents=True)
    (dest / RELEASE_MARK).write_text("A student release of the ospace lessons (python -m ospace_lib.course); "
                                     "the next release replaces this folder.\n")
    for p in sorted(source.iterdir()):   # what the lessons read beside them (lesson 07: lesson 06's network)
        if p.is_file() and p.suffix != ".ipynb" and not p.name.startswith("."):
            shutil.copy2(p, dest / p.name)
    written = []
    for p in notebooks:
        nb = release_notebook(json.loads(p.read_text()), p.name)
        q = dest / p.name
        q.write_text(json.dumps(nb, indent=1, ensure_ascii=False) + "\n")
        written.append(q)
    return written


def coalesce_streams(path: Path | str) -> bool:
    """Tidy an executed notebook: merge consecutive outputs of the same stream (stdout,
    stderr) of every code cell, as nbval compares them, and drop the saved widget state
    (a live widget's state changes on every run and cannot be replayed without a kernel).
    Rewrites the notebook when something changed, and says so."""
    path = Path(path)
    nb = json.loads(path.read_text())
    changed = nb.get("metadata", {}).pop("widgets", None) is not None
    for c in nb["cells"]:
        if c["cell_type"] != "code":
            continue
        out = []
        for o in c.get("outputs", []):
            if (out and o.get("output_type") == "stream" and out[-1].get("output_type") == "stream"
                    and out[-1]["name"] == o["name"]):
                text = "".join(out[-1]["text"]) + "".join(o["text"])
                out[-1]["text"] = text.splitlines(keepends=True)
                changed = True
            else:
                out.append(o)
        c["outputs"] = out
    if changed:
        path.write_text(json.dumps(nb, indent=1, ensure_ascii=False) + "\n")
    return changed


#: The repository root of a source checkout (docs/, notebooks/ and reports/ beside the package).
ROOT = Path(__file__).resolve().parents[1]


#: nbval's marker of a cell whose output it does not compare (the line the site leaves out).
NBVAL_IGNORE = "# NBVAL_IGNORE_OUTPUT"
_LESSON = re.compile(r"(?<![\w\[/])([Ll]esson (\d\d))(?![\w\]])")
_README = re.compile(r"(?<![\w\[`])the README(?![\w\]`])")
_CODE = re.compile(r"(```.*?```|`[^`\n]*`)", re.S)


def link_names(text: str, lessons: dict, readme: str | None = None) -> str:
    """Markdown ``text`` with each mention of a lesson ("lesson 04") made a link to its
    page, ``lessons`` mapping its two digits to the link's target; and with ``readme``,
    "the README" made a link to it. Code (spans and fenced blocks) and link texts are left
    as they are, as are lessons that ``lessons`` does not hold."""
    def names(part: str) -> str:
        part = _LESSON.sub(lambda m: f"[{m.group(1)}]({lessons[m.group(2)]})" if m.group(2) in lessons
                           else m.group(0), part)
        return _README.sub(f"[the README]({readme})", part) if readme else part

    return "".join(p if k % 2 else names(p) for k, p in enumerate(_CODE.split(text)))


def stage_book(dest: Path | str, root: Path | str = ROOT) -> Path:
    """Lay out the site's sources in ``dest`` (made anew): ``docs/`` and the README as
    ``readme.md``, the lesson notebooks under ``lessons/`` and the report (``results.md``
    and its figures) under ``results/``. Mentions of a lesson, and of the README in the
    pages, become links (:func:`link_names`), and nbval's markers leave the cells they lead
    (their reasons, the comments after them, stay). Returns ``dest``."""
    root, dest = Path(root), Path(dest)
    missing = [d for d in ("docs", "notebooks") if not (root / d).is_dir()]
    if missing:
        raise CourseError(f"{root}: no {' or '.join(d + '/' for d in missing)} here; the course site is built from "
                          "a clone of the repository (an installed package holds the library alone)")
    if dest.exists():
        shutil.rmtree(dest)
    shutil.copytree(root / "docs", dest)
    notebooks = sorted((root / "notebooks").glob("*.ipynb"))
    numbered = {p.name[:2]: p.name for p in notebooks if p.name[:2].isdigit()}
    from_docs = {k: f"lessons/{v}" for k, v in numbered.items()}
    readme = root / "README.md"
    has_readme = readme.is_file()
    for page in sorted(dest.glob("*.md")):
        page.write_text(link_names(page.read_text(), from_docs, "readme.md" if has_readme else None))
    if has_readme:
        # the README's links to the docs point into docs/ of the repository; here they are beside it
        text = readme.read_text().replace("](docs/", "](")
        (dest / "readme.md").write_text(link_names(text, from_docs))
    (dest / "lessons").mkdir()
    for p in notebooks:
        # the site shows each exercise's solution folded ("hide-input"): a reader sees the task,
        # the check and its verdict, and opens the solution only on purpose
        nb = json.loads(p.read_text())
        for c in nb["cells"]:
            if _meta(c).get("solution"):
                tags = c.setdefault("metadata", {}).setdefault("tags", [])
                if "hide-input" not in tags:
                    tags.append("hide-input")
            if c["cell_type"] == "markdown":
                text = link_names(_source(c), numbered, "../readme.md" if has_readme else None)
                c["source"] = text.splitlines(keepends=True)
            elif c["cell_type"] == "code" and _source(c).startswith(NBVAL_IGNORE):
                # the marker is for nbval; the comment after it, which says why, is for the reader
                c["source"] = _source(c)[len(NBVAL_IGNORE):].lstrip("\n").splitlines(keepends=True)
        (dest / "lessons" / p.name).write_text(json.dumps(nb, indent=1, ensure_ascii=False) + "\n")
    res = dest / "results"
    res.mkdir()
    figures = sorted((root / "reports" / "figures").glob("*.png"))
    for p in figures:
        shutil.copy2(p, res / p.name)
    report = (root / "reports" / "results.md").read_text()
    caption = {"multigroup_share.png": "The share of multi-group frames of Cocktail Party over time, and the split.",
               "test_frames.png": "Test frames of the paper's model: the two best and the two worst (truth above).",
               "fold_f1.png": ("Test F1 on the five sequential folds: our protocol on the GCFF .mat file, and "
                               "DANTE's protocol on the DS_utils file beside its authors' saved results."),
               "newroom.png": "A new room: F1 against the number of labelled frames, beside GCFF.",
               "robustness.png": "F1 against position noise, orientation noise and people dropped."}
    figs = ["", "## Figures", ""]
    for p in figures:
        figs += [f"![{caption.get(p.name, p.stem)}]({p.name})", "", caption.get(p.name, p.stem), ""]
    (res / "index.md").write_text(report.rstrip("\n") + "\n" + "\n".join(figs))
    return dest


#: Where a system copy of MathJax 2 may be (Debian's ``libjs-mathjax``); ``$OSPACE_MATHJAX`` overrides.
MATHJAX_DIRS = ("/usr/share/javascript/mathjax",)
# the parts of MathJax 2 that TeX input and CommonHTML output need (about 1.5 MB of its 54)
_MATHJAX_PARTS = ("MathJax.js", "config/TeX-AMS_CHTML.js", "jax/input/TeX", "jax/output/CommonHTML",
                  "jax/element", "extensions", "fonts/HTML-CSS/TeX/woff")


def _local_mathjax(static: Path) -> bool:
    """Copy a local MathJax 2 into ``static/mathjax`` when there is one, so the site renders its
    formulas offline; without one, Sphinx's default (MathJax from its CDN) stays."""
    import os

    for d in filter(None, (os.environ.get("OSPACE_MATHJAX"), *MATHJAX_DIRS)):
        d = Path(d)
        if (d / "MathJax.js").is_file() and (d / "config" / "TeX-AMS_CHTML.js").is_file():
            for part in _MATHJAX_PARTS:
                src, dst = d / part, static / "mathjax" / part
                if src.is_dir():
                    shutil.copytree(src, dst, dirs_exist_ok=True)
                elif src.is_file():
                    dst.parent.mkdir(parents=True, exist_ok=True)
                    shutil.copy2(src, dst)
            return True
    return False


def build_book(out: Path | str, root: Path | str = ROOT, quiet: bool = True) -> Path:
    """Build the course site into ``out/html`` from ``out/src`` (see :func:`stage_book`);
    returns the path of its ``index.html``. Nothing is executed: the notebooks' stored
    outputs are rendered. Formulas use a local MathJax when the machine has one (Debian's
    ``libjs-mathjax``), else MathJax's CDN. Raises RuntimeError when Sphinx fails."""
    from sphinx.cmd.build import build_main

    out = Path(out)
    src = stage_book(out / "src", root)
    html = out / "html"
    args = ["-b", "html", "-E", "-d", str(out / "doctrees"), str(src), str(html)]
    if _local_mathjax(src / "_static"):
        # MathJax 2: no MathJax 3 configuration object (myst would write one), which MathJax 2 misreads
        args[:0] = ["-D", "html_static_path=_static", "-D", "mathjax_path=mathjax/MathJax.js?config=TeX-AMS_CHTML",
                    "-D", "myst_update_mathjax=0"]
    if quiet:
        args.insert(0, "-q")
    rc = build_main(args)
    if rc:
        raise RuntimeError(f"sphinx-build failed with status {rc}")
    return html / "index.html"


def main(argv=None) -> int:
    """``python -m ospace_lib.course SOURCE DEST`` (the student release),
    ``... coalesce NOTEBOOK...`` (merge stream outputs), ``... book OUT`` (the site)."""
    argv = sys.argv[1:] if argv is None else argv
    if argv and argv[0] == "coalesce":
        for p in argv[1:]:
            if coalesce_streams(p):
                print(f"{p}: stream outputs merged")
        return 0
    if len(argv) == 2 and argv[0] == "book":
        try:
            index = build_book(argv[1])
        except CourseError as e:
            print(f"error: {e}", file=sys.stderr)
            return 2
        print(f"course site: {index}")
        return 0
    if len(argv) != 2:
        print("usage: python -m ospace_lib.course SOURCE_DIR DEST_DIR | coalesce NOTEBOOK... | book OUT_DIR",
              file=sys.stderr)
        return 2
    try:
        written = release(argv[0], argv[1])
    except CourseError as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    n = sum(len(exercises(json.loads(p.read_text()), p.name)) for p in sorted(Path(argv[0]).glob("*.ipynb")))
    print(f"student release: {len(written)} notebooks, {n} exercises -> {argv[1]}/")
    return 0


if __name__ == "__main__":  # pragma: no cover
    raise SystemExit(main())
