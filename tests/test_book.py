"""The course site (`make book`): built from the stored outputs, every lesson a page in
pipeline order, with its figures and no error output; then opened in headless Chromium.

The build needs only Sphinx and myst-nb (pinned). The browser part needs the system's
``chromium`` (Debian's package; ``make test`` installs it when it can): without it those tests
are skipped, saying why, and under CI too, since the site itself is still built and checked.
"""

import json
import re
import shutil
import struct
import subprocess
import tempfile
from html.parser import HTMLParser
from pathlib import Path

import pytest

from ospace_lib.course import build_book

ROOT = Path(__file__).resolve().parents[1]
LESSONS = sorted(p.stem for p in (ROOT / "notebooks").glob("[0-9][0-9]_*.ipynb"))
CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser") or shutil.which("google-chrome")

# myst-parser 5.2 on Sphinx 9 warns of an API Sphinx 11 removes; not ours to fix
pytestmark = pytest.mark.filterwarnings("ignore::PendingDeprecationWarning:myst_parser.*")


@pytest.fixture(scope="module")
def site(tmp_path_factory):
    out = tmp_path_factory.mktemp("book")
    return build_book(out).parent


def _solutions_in(lesson) -> int:
    nb = json.loads((ROOT / "notebooks" / f"{lesson}.ipynb").read_text())
    return sum(bool(c.get("metadata", {}).get("nbgrader", {}).get("solution")) for c in nb["cells"])


def _images_in(lesson) -> int:
    nb = json.loads((ROOT / "notebooks" / f"{lesson}.ipynb").read_text())
    return sum("image/png" in o.get("data", {}) for c in nb["cells"] if c["cell_type"] == "code"
               for o in c.get("outputs", []))


class _Page(HTMLParser):
    def __init__(self):
        super().__init__()
        self.imgs, self.links, self.classes, self.title = [], [], [], ""
        self._in_title = False

    def handle_starttag(self, tag, attrs):
        a = dict(attrs)
        if tag == "img":
            self.imgs.append(a.get("src", ""))
        if tag == "a" and a.get("href"):
            self.links.append(a["href"])
        self.classes += (a.get("class") or "").split()
        self._in_title = tag == "title"

    def handle_data(self, data):
        if self._in_title:
            self.title += data

    def handle_endtag(self, tag):
        self._in_title = False


def _parse(path) -> _Page:
    p = _Page()
    p.feed(Path(path).read_text())
    return p


def test_every_lesson_is_a_page_in_pipeline_order(site):
    index = _parse(site / "index.html")
    lesson_links = [h for h in index.links if h.startswith("lessons/")]
    order = list(dict.fromkeys(h.split("#")[0][len("lessons/"):-len(".html")] for h in lesson_links))
    assert order == LESSONS, f"table of contents {order}, expected the lessons in order {LESSONS}"
    # every page of docs/ is in the table of contents, and the report
    pages = sorted(f"{p.stem}.html" for p in (ROOT / "docs").glob("*.md") if p.stem != "index")
    assert "experiments.html" in pages
    for page in pages + ["results/index.html"]:
        assert page in index.links, page


def test_each_lesson_page_has_its_figures_and_no_error_output(site):
    for lesson in LESSONS:
        page = _parse(site / "lessons" / f"{lesson}.html")
        imgs = [s for s in page.imgs if "_images/" in s]
        assert len(imgs) == _images_in(lesson), f"{lesson}: {len(imgs)} figures on the page, {_images_in(lesson)} in the notebook"
        for src in imgs:
            assert (site / "lessons" / src).resolve().is_file(), f"{lesson}: missing figure {src}"
        text = (site / "lessons" / f"{lesson}.html").read_text()
        assert "Traceback (most recent call last)" not in text and "output stderr" not in text, lesson
        # exercises: the solution folded, the check and its verdict in view
        assert text.count("Show the solution") == _solutions_in(lesson), f"{lesson}: every solution folded, none else"
        assert text.count("<pre><span></span>✓ my_") == _solutions_in(lesson), f"{lesson}: each check's verdict is on the page"
        assert not any(c in ("traceback", "stderr", "error") for c in page.classes), lesson


def test_the_results_page_has_the_report_tables_and_figures(site):
    text = (site / "results" / "index.html").read_text()
    assert text.count("<table") >= 5, "the tables of reports/results.md"
    assert "paper-weighted" in text
    assert "The paper’s claims, checked" in text or "The paper's claims, checked" in text
    page = _parse(site / "results" / "index.html")
    figs = sorted(p.name for p in (ROOT / "reports" / "figures").glob("*.png"))
    assert len([s for s in page.imgs if s.endswith(".png")]) == len(figs) > 0


def test_mentions_of_lessons_and_of_the_readme_are_links(site):
    """The pages name each other in prose ("lesson 04", "the README"): on the site those are
    links to the pages, and the README's links to its own sections land on a heading. nbval's
    markers are for the tests, not the reader."""
    page = _parse(site / "lessons" / "05_augmentation.html")
    assert {"02_room_mapping.html", "04_ospace_heatmaps.html"} <= set(page.links)
    exp = _parse(site / "experiments.html")
    assert "readme.html" in exp.links and "lessons/10_beyond_the_paper.html" in exp.links
    readme = (site / "readme.html").read_text()
    inner = [h[1:] for h in _parse(site / "readme.html").links if h.startswith("#") and len(h) > 1]
    assert "benchmarks" in inner and all(f'id="{a}"' in readme for a in inner)
    assert all("NBVAL_IGNORE_OUTPUT" not in (site / "lessons" / f"{lesson}.html").read_text() for lesson in LESSONS)
    for lesson in LESSONS:             # every link between pages lands on a page that was built
        path = site / "lessons" / f"{lesson}.html"
        for h in _parse(path).links:
            if not h.startswith(("http", "#", "mailto:")):
                assert (path.parent / h.split("#")[0]).resolve().is_file(), f"{lesson}: broken link {h}"


def _chromium(*args, timeout=120):
    if not CHROMIUM:
        pytest.skip("no chromium on this machine (Debian's `chromium` package): the site was built and checked, "
                    "but not opened in a browser; `apt-get install -y chromium`, or `make test` as root, adds it")
    with tempfile.TemporaryDirectory(prefix="ospace-chromium-") as profile:
        cmd = [CHROMIUM, "--headless", "--no-sandbox", "--disable-gpu", "--disable-dev-shm-usage",
               "--no-first-run", f"--user-data-dir={profile}", *args]
        return subprocess.run(cmd, capture_output=True, text=True, timeout=timeout)


def test_chromium_renders_every_lesson_with_its_figures(site):
    for lesson in LESSONS:
        url = (site / "lessons" / f"{lesson}.html").as_uri()
        r = _chromium("--virtual-time-budget=8000", "--dump-dom", url)
        assert r.returncode == 0, f"{lesson}: chromium failed: {r.stderr[-500:]}"
        dom = r.stdout
        title = re.search(r"<h1>(.*?)<a", dom, re.S)
        assert title and lesson[:2] in title.group(1), f"{lesson}: no lesson title in the rendered page"
        n = len(re.findall(r'<img [^>]*src="[^"]*_images/', dom))
        assert n == _images_in(lesson), f"{lesson}: the browser shows {n} figures, the notebook has {_images_in(lesson)}"
        assert "Traceback (most recent call last)" not in dom, lesson
        if lesson.startswith("04") and (site / "_static" / "mathjax" / "MathJax.js").is_file():
            # built with the machine's MathJax (Debian's libjs-mathjax): the formulas are typeset
            assert "MathJax_CHTML" in dom, f"{lesson}: the formulas were not typeset by the local MathJax"


def test_chromium_screenshot_of_a_lesson_is_not_blank(site, tmp_path):
    shot = tmp_path / "lesson04.png"
    r = _chromium("--window-size=1200,1600", f"--screenshot={shot}", (site / "lessons" / "04_ospace_heatmaps.html").as_uri())
    assert r.returncode == 0 and shot.is_file(), r.stderr[-500:]
    data = shot.read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n"
    w, h = struct.unpack(">II", data[16:24])
    assert (w, h) == (1200, 1600)
    assert len(data) > 50_000, "a page with text and figures does not compress to a few kilobytes"


def test_the_site_needs_a_clone_of_the_repository(tmp_path):
    """An installed package has no docs/ or notebooks/: one clear error, not a traceback."""
    from ospace_lib.course import CourseError, stage_book

    with pytest.raises(CourseError, match=r"no docs/ or notebooks/ here; the course site is built from a clone"):
        stage_book(tmp_path / "site", root=tmp_path / "site-packages")
