import hashlib

import pytest

from ospace_lib.datasets import find_dataset, load_dataset
from ospace_lib.fetch import SOURCES, FetchError, fetch

from conftest import require_dataset


@pytest.fixture
def shared_root():
    """The data root holding the shared copies (skipped when absent, a failure under CI)."""
    return require_dataset("CocktailParty").parent.parent


def _local(root):
    def url_for(rel, url):
        return (root / rel).as_uri()
    return url_for


def test_sources_cover_every_name():
    assert set(SOURCES) >= {"CocktailParty", "CoffeeBreak/Seq1", "CoffeeBreak/Seq2", "SALSA"}
    for name, files in SOURCES.items():
        for rel, url, sha in files:
            assert url.startswith("https://raw.githubusercontent.com/") and len(sha) == 64


def test_fetch_from_file_urls_then_found_by_name(tmp_path, monkeypatch, shared_root):
    monkeypatch.setenv("OSPACE_CACHE", str(tmp_path))
    monkeypatch.setenv("OSPACE_DATA", "")
    folder = fetch("CoffeeBreak/Seq2", url_for=_local(shared_root), progress=False)
    assert folder == tmp_path / "gcff" / "CoffeeBreak" / "Seq2"
    assert find_dataset("CoffeeBreak/Seq2") == folder
    assert len(load_dataset("CoffeeBreak/Seq2")) == 74
    # a second fetch keeps verified files: no download needed at all
    fetch("CoffeeBreak/Seq2", url_for=lambda rel, url: "file:///nonexistent", progress=False)


def test_fetch_rejects_a_wrong_checksum(tmp_path, shared_root):
    bad = tmp_path / "bad.mat"
    bad.write_bytes(b"not the file")

    with pytest.raises(FetchError, match="does not match"):
        fetch("CocktailParty", cache=tmp_path / "c", url_for=lambda rel, url: bad.as_uri(), progress=False)
    assert not list((tmp_path / "c").rglob("*.mat"))  # nothing half-written left behind


def test_fetch_unknown_and_unreachable(tmp_path):
    with pytest.raises(FetchError, match="unknown dataset"):
        fetch("Nope", cache=tmp_path)
    with pytest.raises(FetchError, match="download failed"):
        fetch("SALSA", cache=tmp_path, url_for=lambda rel, url: (tmp_path / "absent").as_uri(), progress=False)


def test_published_checksums_match_shared_copies(shared_root):
    for files in SOURCES.values():
        for rel, _, sha in files:
            assert hashlib.sha256((shared_root / rel).read_bytes()).hexdigest() == sha, rel
