"""Download the public datasets into the user cache, verifying every file's SHA-256.

The cache (``$OSPACE_CACHE`` or ``~/.cache/ospace_lib``) is laid out like the shared data
folder (``gcff/CocktailParty/features.mat``, ``dsutils/SALSA/features.txt``...), so
:func:`ospace_lib.datasets.find_dataset` finds fetched datasets by name.
"""

from __future__ import annotations

import hashlib
import os
import shutil
import tempfile
import urllib.request
from pathlib import Path

__all__ = ["SOURCES", "cache_dir", "fetch", "FetchError"]

_GCFF = ("https://raw.githubusercontent.com/vrichter/group-assignment-datasets/"
         "c972840fe5235d7b24772bd95a3c9d6909ec59aa/data/octave/{name}/{file}")
_DANTE = ("https://raw.githubusercontent.com/mswoff/DANTE/"
          "2571aefde15bedbede09a92911bc8f4a29281c99/datasets/{folder}/DS_utils/{file}")

_SHA = {
    "gcff/CocktailParty/features.mat": "4965443a6c5bdb1272d8b57f41f3407c590d248210fe355995ef9e8981d6a8a6",
    "gcff/CocktailParty/groundtruth.mat": "242641d65e448cd4e10967cb9e1dd821a6e16c13b8323f0c6e53fd262d18417a",
    "gcff/CocktailParty/settings.mat": "4b7a1188ac2bbd046c7f0e77747fadb3224f06486b667aa79e442c908e321493",
    "gcff/CocktailParty/settings_gc.mat": "3bf4fdaf49ff4a4d8f8f789163420e6c8db46f0e619801a2a6f59c80095af81d",
    "gcff/CoffeeBreak/Seq1/features.mat": "e17c0723ef96377753a7e9ef99b1600c1be244f34d60928e886515184d63ba36",
    "gcff/CoffeeBreak/Seq1/groundtruth.mat": "d8378aff5fbc7f6cf0902941e64ecd3a8757bc753594f5cd0d1ec4d0cc526c9e",
    "gcff/CoffeeBreak/Seq1/settings.mat": "3c6982e1a732942be60a1bfacde5deef58cc98e4223a1b2b4070289c96e543f3",
    "gcff/CoffeeBreak/Seq1/settings_gc.mat": "973c51cdf8544f9befe1ae4582bd6b5047a86ef54c9718a27125c311d8727ac9",
    "gcff/CoffeeBreak/Seq2/features.mat": "469b26c76031f2dab5332d0be4691a43c03ade121086a4539c13139def9bc15b",
    "gcff/CoffeeBreak/Seq2/groundtruth.mat": "71f8405f3a08e193686fcd005b6a6e18986ace4afcc19edbf2cc616dccb69e05",
    "gcff/CoffeeBreak/Seq2/settings.mat": "9ffb85ef2713bead55205465b581709314c915e6cd66317034642ec801573b76",
    "gcff/CoffeeBreak/Seq2/settings_gc.mat": "df4d13584d51faf85b71e5ddc927875ab9ba110a0792484d8865c1a78c111c7d",
    "dsutils/SALSA/features.txt": "815fcb50a893e496090cb901a825148a22755c92f36fc69f076f9cff7b819213",
    "dsutils/SALSA/group_names.txt": "ce049158548b1e1d58bd017497e809c6d110d97ed9561232ad09d6fb9cf9a17c",
    "dsutils/CocktailParty/features.txt": "05ff8cc6850b285af809b4d7ffbdb5b22be7e8b52fc1c488cc9e733bd5b71586",
    "dsutils/CocktailParty/group_names.txt": "cbdf642f4588a61c09e1ce87d6b76270da8511fc9a3bf2bee58851a7dfdf6a62",
}


def _sources():
    out = {}
    for rel in _SHA:
        kind, *mid, file = rel.split("/")
        name = "/".join(mid)
        if kind == "gcff":
            url = _GCFF.format(name=name, file=file)
            key = name
        else:
            folder = {"SALSA": "SALSA_all", "CocktailParty": "cocktail_party"}[name]
            url = _DANTE.format(folder=folder, file=file)
            key = f"dsutils/{name}" if name == "CocktailParty" else name
        out.setdefault(key, []).append((rel, url, _SHA[rel]))
    return out


#: name -> list of (path under the cache, public URL, SHA-256)
SOURCES = _sources()


class FetchError(RuntimeError):
    """A download failed or a file did not match its published checksum."""


def cache_dir() -> Path:
    """The user cache for downloaded datasets: ``$OSPACE_CACHE`` or ``~/.cache/ospace_lib``."""
    return Path(os.environ.get("OSPACE_CACHE") or Path.home() / ".cache" / "ospace_lib").expanduser()


def _sha256(path: Path) -> str:
    h = hashlib.sha256()
    with open(path, "rb") as fh:
        for chunk in iter(lambda: fh.read(1 << 20), b""):
            h.update(chunk)
    return h.hexdigest()


def fetch(name: str, *, cache: Path | None = None, url_for=None, progress: bool = True) -> Path:
    """Download dataset ``name`` into the cache and return its folder.

    Files already present with the right checksum are kept. ``url_for(rel, url)`` may
    rewrite each URL (tests point it at ``file://`` copies).
    """
    from tqdm.auto import tqdm

    if name not in SOURCES:
        raise FetchError(f"unknown dataset {name!r}; fetchable: {', '.join(SOURCES)}")
    root = Path(cache) if cache is not None else cache_dir()
    files = SOURCES[name]
    for rel, url, sha in tqdm(files, desc=f"fetch {name}", unit="file", disable=not progress):
        dest = root / rel
        if dest.is_file() and _sha256(dest) == sha:
            continue
        src = url_for(rel, url) if url_for else url
        dest.parent.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(dir=dest.parent, prefix=".part-")
        try:
            with os.fdopen(fd, "wb") as out, urllib.request.urlopen(src, timeout=60) as resp:
                shutil.copyfileobj(resp, out)
            got = _sha256(Path(tmp))
            if got != sha:
                raise FetchError(f"{src}: SHA-256 {got} does not match the published {sha}")
            os.replace(tmp, dest)
        except OSError as e:
            raise FetchError(f"{src}: download failed ({e})") from None
        finally:
            if os.path.exists(tmp):
                os.unlink(tmp)
    return root / files[0][0].rsplit("/", 1)[0]
