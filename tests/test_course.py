"""The workbook as a course: every lesson 02-08 and 11 has exercises, ``make student`` writes the
release, and each check cell passes on its solution and FAILS on the release's stub (a check
that cannot fail is a bug of the course, caught here).

Each exercise runs as a student's kernel would run it, without the rest of the lesson: the
notebook's first code cell (its imports and data), then the solution cells of the notebook's
exercises up to this one, then the check cell, in a fresh namespace, from ``notebooks/``.
"""

import contextlib
import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

from conftest import require_dataset
from ospace_lib.course import BEGIN, END, STUB, CourseError, exercises, release, release_notebook, stub_source

ROOT = Path(__file__).resolve().parents[1]
NOTEBOOKS = ROOT / "notebooks"
LESSONS = ["02_room_mapping", "03_people_features", "04_ospace_heatmaps", "05_augmentation",
           "06_model_and_training", "07_decoding_groups", "08_data_imbalance", "11_a_new_room"]
ALL = [(lesson, ex.grade_id) for lesson in LESSONS for ex in exercises(NOTEBOOKS / f"{lesson}.ipynb")]


def _nb(lesson):
    return json.loads((NOTEBOOKS / f"{lesson}.ipynb").read_text())


@contextlib.contextmanager
def _in_notebooks():
    old = os.getcwd()
    os.chdir(NOTEBOOKS)
    try:
        yield
    finally:
        os.chdir(old)


def _setup_source(nb) -> str:
    first = next(c for c in nb["cells"] if c["cell_type"] == "code")
    return "".join(line for line in "".join(first["source"]).splitlines(keepends=True) if not line.startswith("%"))


_SETUP = {}


def _setup(lesson) -> dict:
    """The namespace after the notebook's first code cell (run once per notebook)."""
    if lesson not in _SETUP:
        ns = {"__name__": "__main__"}
        with _in_notebooks(), contextlib.redirect_stdout(open(os.devnull, "w")):
            exec(compile(_setup_source(_nb(lesson)), f"{lesson} setup", "exec"), ns)
        _SETUP[lesson] = ns
    return dict(_SETUP[lesson])


def _run(lesson, grade_id, released: bool):
    """Run exercise ``grade_id`` (solutions or stubs up to it, then its check); returns the
    exception the check raised, or None."""
    ns = _setup(lesson)
    with _in_notebooks(), contextlib.redirect_stdout(open(os.devnull, "w")):
        for ex in exercises(NOTEBOOKS / f"{lesson}.ipynb"):
            exec(compile(ex.stub if released else ex.solution, f"{lesson} {ex.grade_id}", "exec"), ns)
            if ex.grade_id == grade_id:
                try:
                    exec(compile(ex.released_check if released else ex.check, f"{lesson} {ex.grade_id}-check", "exec"), ns)
                except Exception as e:           # noqa: BLE001 - the check's verdict
                    return e
                return None
    raise AssertionError(f"{lesson} has no exercise {grade_id}")


def test_every_lesson_has_two_or_three_exercises():
    per = {lesson: [g for l, g in ALL if l == lesson] for lesson in LESSONS}
    for lesson, ids in per.items():
        assert 2 <= len(ids) <= 3, (lesson, ids)
        assert all(g.startswith("ex" + lesson[:2] + "-") for g in ids), (lesson, ids)
    # the exercises the course promises
    must = {"03_people_features": "ex03-yaw-bucket", "04_ospace_heatmaps": "ex04-centres",
            "05_augmentation": "ex05-flip-heatmap", "07_decoding_groups": "ex07-nms", "08_data_imbalance": "ex08-weights",
            "11_a_new_room": "ex11-best-cut"}
    for lesson, gid in must.items():
        assert gid in per[lesson], (lesson, gid)
    assert "ex07-assign" in per["07_decoding_groups"]


def test_every_check_asserts_and_compares_with_the_library():
    for lesson in LESSONS:
        for ex in exercises(NOTEBOOKS / f"{lesson}.ipynb"):
            assert "assert " in ex.check, (lesson, ex.grade_id)
            assert "from ospace_lib" in ex.check or "import ospace_lib" in ex.check, (lesson, ex.grade_id)
            assert "NBVAL_IGNORE_OUTPUT" not in ex.check, (lesson, ex.grade_id)


@pytest.mark.parametrize("lesson, grade_id", ALL, ids=[g for _, g in ALL])
def test_check_passes_on_the_solution_and_fails_on_the_stub(lesson, grade_id):
    for name in ("CocktailParty", "CoffeeBreak/Seq1", "SALSA"):
        require_dataset(name)
    err = _run(lesson, grade_id, released=False)
    assert err is None, f"{lesson} {grade_id}: the check fails on the teacher's solution: {type(err).__name__}: {err}"
    err = _run(lesson, grade_id, released=True)
    assert err is not None, f"{lesson} {grade_id}: the check passes on the stub, so it cannot tell right from wrong"
    assert isinstance(err, (AssertionError, NotImplementedError)), \
        f"{lesson} {grade_id}: on the stub the check should fail on an assert or the stub's NotImplementedError, not {err!r}"


def test_a_release_never_deletes_a_folder_it_did_not_write(tmp_path):
    """Into a folder that holds the sources, or one that is not an earlier release: refused,
    nothing touched. An earlier release is replaced, and the files beside the lessons that
    they read (lesson 06's saved network, for lesson 07) come along."""
    proj = tmp_path / "proj"
    (proj / "notebooks").mkdir(parents=True)
    lesson = proj / "notebooks" / "03_people_features.ipynb"
    lesson.write_bytes((NOTEBOOKS / lesson.name).read_bytes())
    (proj / "notebooks" / "lesson06_network.npz").write_bytes(b"weights")
    (proj / "README.md").write_text("precious")
    mine = tmp_path / "mine"
    mine.mkdir()
    (mine / "notes.txt").write_text("mine")
    for dest in (proj, tmp_path, mine):
        r = subprocess.run([sys.executable, "-m", "ospace_lib.course", str(proj / "notebooks"), str(dest)],
                           capture_output=True, text=True)
        assert r.returncode == 2 and r.stderr.startswith("error: ") and "Traceback" not in r.stderr, r.stderr
    assert (proj / "README.md").read_text() == "precious" and lesson.is_file() and (mine / "notes.txt").is_file()
    out = tmp_path / "student"
    for _ in range(2):   # the second run replaces the first
        written = release(proj / "notebooks", out)
    assert [p.name for p in written] == [lesson.name]
    assert (out / "lesson06_network.npz").read_bytes() == b"weights"
    # a release written before the mark (the lessons alone, a student's run beside them) is replaced too
    old = tmp_path / "old"
    (old / "models").mkdir(parents=True)
    (old / lesson.name).write_text("{}")
    release(proj / "notebooks", old)
    assert not (old / "models").exists() and (old / ".ospace-student-release").is_file()


def test_make_student_writes_a_release_without_solutions(tmp_path):
    out = tmp_path / "student"
    before = {p.name: p.read_bytes() for p in NOTEBOOKS.glob("*.ipynb")}
    r = subprocess.run([sys.executable, "-m", "ospace_lib.course", str(NOTEBOOKS), str(out)],
                       capture_output=True, text=True, check=True)
    assert f"{len(ALL)} exercises" in r.stdout
    assert {p.name: p.read_bytes() for p in NOTEBOOKS.glob("*.ipynb")} == before, "the release changed the sources"
    assert sorted(p.name for p in out.glob("*.ipynb")) == sorted(before)
    for p in sorted(out.glob("*.ipynb")):
        text = p.read_text()
        assert BEGIN not in text and END not in text, p.name
        nb = json.loads(text)
        src = _nb(p.stem)
        assert len(nb["cells"]) == len(src["cells"])
        for c, s in zip(nb["cells"], src["cells"]):
            # the same metadata (nbgrader's ids and points), but not when the teacher's kernel ran it
            assert c["cell_type"] == s["cell_type"] and "execution" not in c["metadata"]
            assert c["metadata"] == {k: v for k, v in s["metadata"].items() if k != "execution"}
            if c["cell_type"] == "code":
                assert c["outputs"] == [] and c["execution_count"] is None, p.name
                if BEGIN not in "".join(s["source"]):
                    assert c["source"] == s["source"] or "".join(c["source"]) == "".join(s["source"])
    for lesson, gid in ALL:
        ex = next(e for e in exercises(NOTEBOOKS / f"{lesson}.ipynb") if e.grade_id == gid)
        rel = json.loads((out / f"{lesson}.ipynb").read_text())["cells"][ex.solution_index]
        assert "".join(rel["source"]) == ex.stub and "raise NotImplementedError()" in ex.stub, (lesson, gid)


def test_stub_keeps_the_signature_and_indentation():
    src = 'def f(x):\n    """doc"""\n    ### BEGIN SOLUTION\n    return x + 1\n    ### END SOLUTION\n\nprint(f)\n'
    assert stub_source(src) == f'def f(x):\n    """doc"""\n    {STUB[0]}\n    {STUB[1]}\n\nprint(f)\n'
    hidden = "assert a\n### BEGIN HIDDEN TESTS\nassert b\n### END HIDDEN TESTS\nprint('ok')"
    assert stub_source(hidden) == "assert a\nprint('ok')"
    for bad in ("### BEGIN SOLUTION\nx = 1\n", "x = 1\n### END SOLUTION\n",
                "### BEGIN SOLUTION\n### BEGIN SOLUTION\n### END SOLUTION\n"):
        with pytest.raises(CourseError):
            stub_source(bad)


def test_malformed_exercises_are_refused():
    def cell(src, **meta):
        return {"cell_type": "code", "metadata": {"nbgrader": meta} if meta else {}, "source": src, "outputs": [],
                "execution_count": None}

    sol = cell("def f():\n    ### BEGIN SOLUTION\n    return 1\n    ### END SOLUTION\n", solution=True, grade_id="ex-a")
    chk = cell("assert f() == 1\n", grade=True, grade_id="ex-a-check")
    assert [e.grade_id for e in exercises({"cells": [sol, chk]})] == ["ex-a"]
    with pytest.raises(CourseError, match="not followed by its check"):
        exercises({"cells": [sol]})
    with pytest.raises(CourseError, match="does not follow its solution"):
        exercises({"cells": [chk]})
    with pytest.raises(CourseError, match="no '### BEGIN SOLUTION'"):
        exercises({"cells": [cell("x = 1\n", solution=True, grade_id="ex-a"), chk]})
    rel = release_notebook({"cells": [sol, chk], "metadata": {}})
    assert "raise NotImplementedError()" in "".join(rel["cells"][0]["source"])
    with pytest.raises(CourseError, match="overwrite"):
        release(NOTEBOOKS, NOTEBOOKS)


def _run_with(lesson, grade_id, source):
    """Like :func:`_run`, with ``source`` in place of exercise ``grade_id``'s solution cell."""
    ns = _setup(lesson)
    with _in_notebooks(), contextlib.redirect_stdout(open(os.devnull, "w")):
        for ex in exercises(NOTEBOOKS / f"{lesson}.ipynb"):
            mine = ex.grade_id == grade_id
            exec(compile(source if mine else ex.solution, f"{lesson} {ex.grade_id}", "exec"), ns)
            if mine:
                try:
                    exec(compile(ex.check, f"{lesson} {ex.grade_id}-check", "exec"), ns)
                except Exception as e:           # noqa: BLE001 - the check's verdict
                    return e
                return None
    raise AssertionError(f"{lesson} has no exercise {grade_id}")


def _solution(lesson, grade_id):
    return next(ex.solution for ex in exercises(NOTEBOOKS / f"{lesson}.ipynb") if ex.grade_id == grade_id)


#: Answers students really write, each made from the teacher's solution by one edit
#: (old -> new), and what the check must say: a substring of its AssertionError's message,
#: or None where the answer is right and must pass. A wrong type returned, an argument
#: ignored, an edge forgotten: each gets a message, never a crash inside the check.
WRONG = [
    ("02_room_mapping", "ex02-homography", "normalised by H[2, 2]",
     [("return np.asarray(K, dtype=float) @", "H = np.asarray(K, dtype=float) @"),
      (".reshape(3)])\n", ".reshape(3)])\n    return H / H[2, 2]\n")], "up to scale"),
    ("02_room_mapping", "ex02-homography", "K forgotten",
     [("return np.asarray(K, dtype=float) @ ", "return ")], "without K"),
    ("02_room_mapping", "ex02-occupancy", "float counts", [("dtype=np.int64", "dtype=float")], "integers"),
    ("03_people_features", "ex03-yaw-bucket", "a loop that needs an array",
     [("return np.floor(np.asarray(yaw, dtype=float) / width + 0.5).astype(np.int64) % N_BUCKETS",
       "return np.array([int(np.floor(y / width + 0.5)) % N_BUCKETS for y in yaw], dtype=np.int64)")],
     "a single number"),
    ("03_people_features", "ex03-yaw-bucket", "wrapped with arctan2 first (right answer)",
     [("np.floor(np.asarray(yaw, dtype=float) / width", "np.floor(np.arctan2(np.sin(yaw), np.cos(yaw)) / width")],
     None),
    ("03_people_features", "ex03-encode", "float64 features",
     [("dtype=np.float32)", "dtype=float)")], "float32"),
    ("03_people_features", "ex03-encode", "25 slots hard-coded",
     [("if p > slots", "if p > 25"), ("np.zeros((slots,", "np.zeros((25,"), ("np.zeros(slots,", "np.zeros(25,")],
     "use the slots argument"),
    ("04_ospace_heatmaps", "ex04-heatmap", "only sigma = 0 refused", [("if sigma <= 0:", "if sigma == 0:")],
     "sigma = -0.5"),
    ("05_augmentation", "ex05-flip-frame", "positions and orientations returned",
     [("return frame.replace(xy=xy, yaw=yaw)", "return xy, yaw")], "return a Frame"),
    ("05_augmentation", "ex05-flip-frame", "the given frame flipped in place",
     [("xy, yaw = frame.xy.copy(), frame.yaw.copy()", "xy, yaw = frame.xy, frame.yaw")], "changed"),
    ("05_augmentation", "ex05-flip-heatmap", "nothing returned for the identity",
     [("fx, fy = flip\n", "fx, fy = flip\n    if not (fx or fy):\n        return None\n")], "return the array"),
    ("06_model_and_training", "ex06-params", "printed, not returned",
     [("return people + head", "print(people + head)")], "whole number"),
    ("07_decoding_groups", "ex07-nms", "Cocktail Party's grid, not the argument",
     [("def my_candidates", "ROOM = Grid(load_dataset('CocktailParty').extent)\n\n\ndef my_candidates"),
      ("centres = grid.centres()[", "centres = ROOM.centres()[")],
     "another grid"),
    ("07_decoding_groups", "ex07-assign", "stride ignored",
     [("proposals = xy + stride *", "proposals = xy + 0.7 *")], "stride"),
    ("07_decoding_groups", "ex07-assign", "the last of equally near candidates",
     [("nearest = d.argmin(axis=1)", "nearest = d.shape[1] - 1 - d[:, ::-1].argmin(axis=1)")], "the first wins"),
    ("07_decoding_groups", "ex07-assign", "float labels",
     [("labels = np.full(len(xy), -1, dtype=int)", "labels = np.full(len(xy), -1.0)")], "integers"),
    ("07_decoding_groups", "ex07-assign", "a list returned (right answer)",
     [("    return labels\n    ### END", "    return labels.tolist()\n    ### END")], None),
    ("08_data_imbalance", "ex08-weights", "people alone counted as groups",
     [("len(f.conversational_groups) > 1", "len(f.groups) > 1")], "alone"),
    ("08_data_imbalance", "ex08-weights", "the two weights swapped",
     [("np.where(multi, n / (2 * n_multi), n / (2 * (n - n_multi)))",
       "np.where(multi, n / (2 * (n - n_multi)), n / (2 * n_multi))")], "multi-group frames weigh"),
    ("08_data_imbalance", "ex08-loss", "printed, not returned",
     [("return float((per_example * w).sum() / w.sum())", "print((per_example * w).sum() / w.sum())")],
     "one number"),
    ("08_data_imbalance", "ex08-loss", "float32, as fit computes (right answer)",
     [("np.asarray(pred, float)", "np.asarray(pred, np.float32)"),
      ("np.asarray(target, float)", "np.asarray(target, np.float32)"),
      ("w = np.asarray(w, dtype=float)", "w = np.asarray(w, dtype=np.float32)")], None),
    ("11_a_new_room", "ex11-best-cut", "the cut and its F1 returned",
     [("return max(score, key=lambda c: (round(score[c], 9), -round(abs(c - 0.5), 9), -c))",
       "best = max(score, key=lambda c: (round(score[c], 9), -round(abs(c - 0.5), 9), -c))\n    return best, score[best]")],
     "return one cut"),
    ("11_a_new_room", "ex11-best-cut", "the higher of two cuts equally near 0.5",
     [("-round(abs(c - 0.5), 9), -c))", "-round(abs(c - 0.5), 9), c))")], "the lower one"),
    ("11_a_new_room", "ex11-adapt", "the cuts returned, not a detector",
     [("    return new\n", "    return new.thresholds_\n")], "return the new detector"),
]


@pytest.mark.parametrize("lesson, grade_id, what, edits, says", WRONG, ids=[f"{g}: {w}" for _, g, w, _, _ in WRONG])
def test_a_common_wrong_answer_gets_a_message_not_a_crash(lesson, grade_id, what, edits, says):
    for name in ("CocktailParty", "CoffeeBreak/Seq1", "SALSA"):
        require_dataset(name)
    source = _solution(lesson, grade_id)
    for old, new in edits:
        assert source.count(old) == 1, f"{grade_id}: the edit {old!r} no longer matches the solution"
        source = source.replace(old, new)
    err = _run_with(lesson, grade_id, source)
    if says is None:
        assert err is None, f"{grade_id} ({what}): a right answer fails the check: {type(err).__name__}: {err}"
    else:
        assert isinstance(err, AssertionError), f"{grade_id} ({what}): the check crashed instead of saying why: {err!r}"
        assert says in str(err), f"{grade_id} ({what}): the message {str(err)!r} does not say {says!r}"


def test_lessons_and_the_readme_named_in_prose_become_links():
    from ospace_lib.course import link_names

    lessons = {"04": "04_ospace_heatmaps.ipynb", "10": "10_beyond_the_paper.ipynb"}
    assert link_names("see lesson 04, and Lesson 10.", lessons) == \
        "see [lesson 04](04_ospace_heatmaps.ipynb), and [Lesson 10](10_beyond_the_paper.ipynb)."
    for kept in ("`lesson 04`", "[lesson 04](x.ipynb)", "lessons/04", "lesson 044", "lesson 05",
                 "```\nlesson 04 and the README\n```", "`the README`"):
        assert link_names(kept, lessons, "readme.md") == kept, kept
    assert link_names("the README's table", lessons, "readme.md") == "[the README](readme.md)'s table"
    assert link_names("the README", lessons) == "the README"        # no README to link to
