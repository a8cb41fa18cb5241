"""Checkpoints that cannot run code: numpy arrays and a JSON manifest in one zip file.

A checkpoint is an ``.npz``-style zip archive, stored uncompressed with fixed
timestamps (so one detector always gives the same bytes and the same SHA-256):

* ``manifest.json``: ``{"format": "ospace-checkpoint", "format_version": 2, "kind": ...,
  "arrays": {name: {"dtype": ..., "shape": [...]}}, ...}`` plus whatever the detector
  needs to rebuild itself (hyper-parameters, feature names, thresholds, training data);
* one ``<name>.npy`` entry per array, read with ``allow_pickle=False``.

:func:`read_checkpoint` checks the archive before it unpacks anything (no repeated,
encrypted or oddly packed entry, nothing that would unpack past :data:`MAX_MANIFEST_BYTES`
or :data:`MAX_ARRAY_BYTES`), then the manifest, every array's ``.npy`` header against it
before its data are read, and that nothing else is in the file; anything else is refused
with a :class:`CheckpointError` that names the file. No pickle is ever loaded: the checkpoints
of earlier releases (a pickle behind an ``ospace-affinity-checkpoint`` header, or a torch
file) are refused, with a word on how to rebuild them.
"""

from __future__ import annotations

import io
import json
import lzma
import math
import zipfile
import zlib
from pathlib import Path

import numpy as np

__all__ = ["CheckpointError", "write_checkpoint", "read_checkpoint", "peek_kind", "register_kind", "load_any", "build_detector",
           "check_thresholds", "rebuild",
           "FORMAT", "FORMAT_VERSION"]

FORMAT = "ospace-checkpoint"
FORMAT_VERSION = 2
MANIFEST = "manifest.json"
#: Array dtypes a checkpoint may hold (no object arrays, so nothing to unpickle).
DTYPES = ("float32", "float64", "int64", "int32", "bool", "uint8")
#: The most bytes a checkpoint's manifest, and all its arrays together, may hold once
#: unpacked (the committed detectors: 6 kB and 11 MB). Checked on the sizes the archive
#: declares before anything is read, so that a small file cannot unpack into gigabytes.
MAX_MANIFEST_BYTES = 1 << 20
MAX_ARRAY_BYTES = 1 << 30
_OLD_PICKLE_HEADER = b"ospace-affinity-checkpoint\n"
_ZIP_MAGIC = b"PK\x03\x04"
_EPOCH = (1980, 1, 1, 0, 0, 0)
#: kind -> the detector class that reads it (each detector module registers its own).
_KINDS = {}


class CheckpointError(ValueError):
    """A file is not a valid ospace checkpoint (the message names the file and why)."""


def _json_default(o):
    if isinstance(o, np.integer):
        return int(o)
    if isinstance(o, np.floating):
        return float(o)
    if isinstance(o, np.ndarray):
        return o.tolist()
    if isinstance(o, tuple):
        return list(o)
    raise TypeError(f"{type(o).__name__} is not JSON serialisable")


def write_checkpoint(path, kind: str, manifest: dict, arrays: dict) -> Path:
    """Write ``arrays`` (name -> ndarray) and ``manifest`` (JSON-able) as a checkpoint of ``kind``.

    The bytes depend only on the content: entries sorted by name, stored, dated 1980-01-01.
    """
    path = Path(path)
    spec = {}
    blobs = {}
    for name in sorted(arrays):
        a = np.ascontiguousarray(arrays[name])
        if a.dtype.name not in DTYPES:
            raise TypeError(f"array {name!r}: dtype {a.dtype} cannot go in a checkpoint (use one of {DTYPES})")
        spec[name] = {"dtype": a.dtype.name, "shape": list(a.shape)}
        buf = io.BytesIO()
        np.lib.format.write_array(buf, a, allow_pickle=False)
        blobs[f"{name}.npy"] = buf.getvalue()
    head = {"format": FORMAT, "format_version": FORMAT_VERSION, "kind": kind, "arrays": spec}
    clash = set(head) & set(manifest)
    if clash:
        raise ValueError(f"manifest keys {sorted(clash)} are reserved")
    text = json.dumps({**head, **manifest}, indent=1, sort_keys=True, default=_json_default)
    if path.is_dir():
        raise IsADirectoryError(f"{path}: is a folder; give the checkpoint's file name (say {path / 'detector.npz'})")
    if path.exists() and not path.is_file():
        raise OSError(f"{path}: not a regular file; give the checkpoint's file name")
    final = path.resolve() if path.is_symlink() else path      # a link keeps pointing at the new file
    tmp = final.with_name(final.name + ".tmp")
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        with zipfile.ZipFile(tmp, "w", compression=zipfile.ZIP_STORED) as z:
            for name, data in [(MANIFEST, text.encode())] + sorted(blobs.items()):
                info = zipfile.ZipInfo(name, date_time=_EPOCH)
                info.external_attr = 0o644 << 16
                z.writestr(info, data)
        tmp.replace(final)
    except OSError as e:      # a read-only folder, a full disk: name the file asked for, leave nothing behind
        tmp.unlink(missing_ok=True)
        raise type(e)(f"{path}: cannot write the checkpoint ({e.strerror or e})") from None
    return path


def _refuse(path, why):
    raise CheckpointError(f"{path}: {why}")


def _open(path: Path, data: bytes | None = None) -> zipfile.ZipFile:
    """The archive at ``path``, or in ``data`` (the bytes already read from ``path``, so
    that what was checked, say against a SHA-256, is what gets loaded)."""
    if data is None:
        if path.is_dir():
            raise FileNotFoundError(f"{path}: is a folder; give the checkpoint file itself")
        if not path.exists():
            raise FileNotFoundError(f"{path}: checkpoint not found")
        if not path.is_file():
            _refuse(path, "not a regular file (a checkpoint is a zip file)")
        with open(path, "rb") as fh:
            start = fh.read(len(_OLD_PICKLE_HEADER))
    else:
        start = bytes(data[:len(_OLD_PICKLE_HEADER)])
    if start == _OLD_PICKLE_HEADER:
        _refuse(path, "a pickled checkpoint of an earlier release; it is not loaded, since unpickling can "
                      "run code. Rebuild it with `python -m ospace_lib pretrain` (or retrain)")
    if not start.startswith(_ZIP_MAGIC):
        _refuse(path, "not an ospace checkpoint (expected a zip of .npy arrays and manifest.json; torch and "
                      "pickle files of earlier releases are not loaded: retrain or rebuild them)")
    try:
        z = zipfile.ZipFile(path if data is None else io.BytesIO(data))
    except _DAMAGED as e:
        _refuse(path, f"a damaged checkpoint ({e})")
    try:
        _check_entries(path, z)
    except BaseException:
        z.close()
        raise
    return z


def _check_entries(path, z: zipfile.ZipFile) -> None:
    """Refuse, before reading any, entries that repeat a name, are encrypted or packed by
    a method other than store or deflate, or would unpack into more than the limits."""
    infos = z.infolist()
    names = [i.filename for i in infos]
    if len(set(names)) != len(names):
        twice = sorted({n for n in names if names.count(n) > 1})
        _refuse(path, f"archive entries {twice} appear more than once")
    total = 0
    for i in infos:
        if i.flag_bits & 0x1:
            _refuse(path, f"entry {i.filename!r} is encrypted")
        if i.compress_type not in (zipfile.ZIP_STORED, zipfile.ZIP_DEFLATED):
            _refuse(path, f"entry {i.filename!r} is packed by zip method {i.compress_type}; a checkpoint's are "
                          "stored (or deflated)")
        if i.filename == MANIFEST and i.file_size > MAX_MANIFEST_BYTES:
            _refuse(path, f"{MANIFEST} would unpack to {i.file_size} bytes, more than {MAX_MANIFEST_BYTES}")
        total += i.file_size
    if total > MAX_ARRAY_BYTES + MAX_MANIFEST_BYTES:
        _refuse(path, f"the archive would unpack to {total} bytes, more than a checkpoint may hold "
                      f"({MAX_ARRAY_BYTES + MAX_MANIFEST_BYTES})")


#: What reading a damaged zip entry raises (a bad CRC, a truncated or corrupt entry, an
#: entry whose packing zipfile cannot undo).
_DAMAGED = (zipfile.BadZipFile, zlib.error, lzma.LZMAError, EOFError, OSError, RuntimeError, NotImplementedError)


def _manifest(path, z) -> dict:
    try:
        m = json.loads(z.read(MANIFEST).decode())
    except RecursionError:        # a RuntimeError, so before _DAMAGED
        _refuse(path, f"{MANIFEST} nests deeper than a manifest does")
    except _DAMAGED as e:
        _refuse(path, f"a damaged checkpoint: {MANIFEST} cannot be read ({e})")
    except KeyError:
        _refuse(path, f"not an ospace checkpoint: a zip archive without {MANIFEST} (torch files of earlier "
                      "releases are not loaded: retrain or rebuild them)")
    except (UnicodeDecodeError, json.JSONDecodeError) as e:
        _refuse(path, f"{MANIFEST} is not valid JSON ({e})")
    if not isinstance(m, dict) or m.get("format") != FORMAT:
        _refuse(path, f"{MANIFEST} does not describe an {FORMAT}")
    if m.get("format_version") != FORMAT_VERSION:
        _refuse(path, f"checkpoint format version {m.get('format_version')!r}; this release reads {FORMAT_VERSION}")
    if not isinstance(m.get("kind"), str) or not isinstance(m.get("arrays"), dict):
        _refuse(path, f"{MANIFEST} lacks its kind or its arrays")
    return m


def peek_kind(path, data: bytes | None = None) -> str:
    """The detector kind a checkpoint holds (its manifest only is read); ``data``: as for
    :func:`read_checkpoint`."""
    path = Path(path)
    with _open(path, data) as z:
        return _manifest(path, z)["kind"]


def read_checkpoint(path, kind: str | None = None, data: bytes | None = None) -> tuple[dict, dict]:
    """The manifest and the arrays of a checkpoint, all checked; ``kind``: the one expected.

    ``data``, when given, holds the file's bytes, already read (the file is then not
    opened again, and ``path`` only names it in messages).

    Raises
    ------
    FileNotFoundError
        If there is no file.
    CheckpointError
        If it is not a checkpoint of this format (or not of ``kind``), an array's dtype or
        shape differs from the manifest, or the archive holds anything else.
    """
    path = Path(path)
    with _open(path, data) as z:
        m = _manifest(path, z)
        if kind is not None and m["kind"] != kind:
            _refuse(path, f"a checkpoint of kind {m['kind']!r}, not {kind!r}")
        spec = m["arrays"]
        names = set(z.namelist())
        want = {f"{n}.npy" for n in spec} | {MANIFEST}
        if names != want:
            extra, missing = sorted(names - want), sorted(want - names)
            _refuse(path, f"archive entries differ from the manifest (extra {extra}, missing {missing})")
        arrays = {}
        for name, s in spec.items():
            if (not isinstance(s, dict) or s.get("dtype") not in DTYPES or not isinstance(s.get("shape"), list)
                    or not all(isinstance(n, int) and not isinstance(n, bool) and n >= 0 for n in s["shape"])):
                _refuse(path, f"array {name!r}: bad entry in the manifest ({s!r})")
            try:
                with z.open(f"{name}.npy") as fh:
                    # the header first: its dtype and shape must be the manifest's before any data is read
                    version = np.lib.format.read_magic(fh)
                    if version not in ((1, 0), (2, 0)):
                        _refuse(path, f"array {name!r}: .npy format version {version}; a checkpoint's are 1.0 or 2.0")
                    header = np.lib.format.read_array_header_1_0 if version == (1, 0) \
                        else np.lib.format.read_array_header_2_0
                    shape, _, dtype = header(fh)
                    if dtype.hasobject:
                        _refuse(path, f"array {name!r} cannot be read without pickle (it holds Python objects)")
                    if dtype.name != s["dtype"] or list(shape) != s["shape"]:
                        _refuse(path, f"array {name!r} is {dtype.name} {list(shape)}, the manifest says "
                                      f"{s['dtype']} {s['shape']}")
                    if math.prod(shape) * dtype.itemsize > z.getinfo(f"{name}.npy").file_size:
                        _refuse(path, f"array {name!r}: the manifest's {s['dtype']} {s['shape']} is more than "
                                      "its entry holds")
                with z.open(f"{name}.npy") as fh:
                    a = np.lib.format.read_array(fh, allow_pickle=False)
            except CheckpointError:
                raise
            except ValueError as e:
                _refuse(path, f"array {name!r} cannot be read without pickle ({e})")
            except _DAMAGED as e:
                _refuse(path, f"a damaged checkpoint: array {name!r} cannot be read ({e})")
            arrays[name] = a
    return m, arrays


def require(path, manifest: dict, keys) -> None:
    """Refuse a manifest without each of ``keys``."""
    missing = [k for k in keys if k not in manifest]
    if missing:
        _refuse(path, f"{MANIFEST} lacks {missing}")


def build_detector(path, cls, params):
    """``cls(**params)`` of a manifest's parameters, refused with a :class:`CheckpointError`
    when they are not a mapping or the constructor rejects them."""
    if not isinstance(params, dict):
        _refuse(path, f"params must be a mapping, got {type(params).__name__}")
    try:
        return cls(**params)
    except (TypeError, ValueError) as e:
        _refuse(path, f"bad detector parameters ({e})")


def check_thresholds(path, thresholds, keys) -> dict:
    """A manifest's per-T thresholds as floats: a number in [0, 1] for each of ``keys``."""
    th = thresholds
    if (not isinstance(th, dict) or set(th) != set(keys)
            or not all(isinstance(v, (int, float)) and not isinstance(v, bool) and 0 <= v <= 1 for v in th.values())):
        _refuse(path, f"thresholds must be a number in [0, 1] for each of {tuple(keys)}, got {th!r}")
    return {T: float(v) for T, v in th.items()}


def register_kind(kind: str):
    """Class decorator: checkpoints of ``kind`` load through this class's ``from_checkpoint``."""
    def deco(cls):
        if _KINDS.get(kind, cls) is not cls:
            raise ValueError(f"checkpoint kind {kind!r} is already read by {_KINDS[kind].__name__}")
        _KINDS[kind] = cls
        return cls
    return deco


def rebuild(cls, manifest: dict, arrays: dict, path):
    """``cls.from_checkpoint(manifest, arrays, path)``, with whatever a manifest of the
    wrong shape makes it raise (a list where a mapping belongs, a string where a number
    does) refused as a :class:`CheckpointError` that names the file."""
    try:
        return cls.from_checkpoint(manifest, arrays, path)
    except CheckpointError:
        raise
    except (TypeError, ValueError, KeyError, IndexError, AttributeError) as e:
        why = " ".join(str(e).split())
        _refuse(path, f"{MANIFEST} does not describe a detector of kind {manifest.get('kind')!r} ({type(e).__name__}: {why})")


def load_any(path, data: bytes | None = None):
    """The detector in a checkpoint of any registered kind (see :func:`ospace_lib.load`);
    ``data``: as for :func:`read_checkpoint`."""
    path = Path(path)
    kind = peek_kind(path, data)
    if kind not in _KINDS:
        _refuse(path, f"unknown detector kind {kind!r}; this release reads {sorted(_KINDS)}")
    manifest, arrays = read_checkpoint(path, kind, data)
    return rebuild(_KINDS[kind], manifest, arrays, path)
