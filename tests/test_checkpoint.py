"""Checkpoints cannot run code, are checked on the way in, and the registry keeps its word."""

import hashlib
import io
import json
import os
import pickle
import zipfile
from pathlib import Path

import numpy as np
import pytest

import ospace_lib
from ospace_lib.checkpoint import CheckpointError, read_checkpoint, write_checkpoint
from ospace_lib.registry import WEIGHTS

ROOT = Path(__file__).resolve().parents[1]


class _Payload:
    """Unpickling this writes a file: the proof that a loader ran code."""

    def __init__(self, target):
        self.target = str(target)

    def __reduce__(self):
        return (Path.write_text, (Path(self.target), "pwned"))


def test_an_old_pickled_checkpoint_is_refused_and_runs_nothing(tmp_path):
    target = tmp_path / "written-by-the-pickle.txt"
    hostile = tmp_path / "hostile.pkl"
    hostile.write_bytes(b"ospace-affinity-checkpoint\n" + pickle.dumps({"kind": "ospace-affinity", "x": _Payload(target)}))
    # the payload works: unpickling it does write the file
    pickle.loads(hostile.read_bytes()[27:])
    assert target.read_text() == "pwned"
    target.unlink()
    for loader in (ospace_lib.load, ospace_lib.AffinityDetector.load, ospace_lib.GroupDetector.load):
        with pytest.raises(CheckpointError, match="hostile.pkl: a pickled checkpoint of an earlier release"):
            loader(hostile)
    assert not target.exists()


def test_a_pickle_hidden_in_an_array_is_refused(tmp_path):
    target = tmp_path / "written.txt"
    good = ospace_lib.pretrained("affinity").save(tmp_path / "good.npz")
    # swap one array for an object array whose pickle writes a file
    evil = tmp_path / "evil.npz"
    with zipfile.ZipFile(good) as src, zipfile.ZipFile(evil, "w") as dst:
        for name in src.namelist():
            data = src.read(name)
            if name == "value.npy":
                buf = io.BytesIO()
                np.lib.format.write_array(buf, np.array([_Payload(target)], dtype=object), allow_pickle=True)
                data = buf.getvalue()
            dst.writestr(name, data)
    with pytest.raises(CheckpointError, match="evil.npz: array 'value' cannot be read without pickle"):
        ospace_lib.load(evil)
    assert not target.exists()


def test_torch_files_and_junk_are_refused(tmp_path):
    import torch

    pt = tmp_path / "model.pt"
    torch.save({"version": 1}, pt)
    junk = tmp_path / "junk.bin"
    junk.write_bytes(b"not a checkpoint at all")
    for path in (pt, junk):
        with pytest.raises(CheckpointError, match=f"{path.name}: not an ospace checkpoint"):
            ospace_lib.load(path)
    with pytest.raises(FileNotFoundError, match="checkpoint not found"):
        ospace_lib.load(tmp_path / "nothing.npz")


def _rewrite(src, dst, manifest=None, arrays=None, extra=None):
    m, a = read_checkpoint(src)
    m = manifest(m) if manifest else m
    a = arrays(a) if arrays else a
    kind = m.pop("kind")
    for k in ("format", "format_version", "arrays"):
        m.pop(k)
    write_checkpoint(dst, kind, m, a)
    if extra:
        with zipfile.ZipFile(dst, "a") as z:
            z.writestr(extra, b"surprise")
    return dst


def test_the_manifest_and_the_arrays_are_checked(tmp_path):
    good = ospace_lib.pretrained("affinity").save(tmp_path / "good.npz")
    cases = {
        "features": (lambda m: {**m, "features": m["features"][::-1]}, None, None, "pair features"),
        "threshold": (lambda m: {**m, "thresholds": {"2/3": 3.0, "1": 0.5}}, None, None, "thresholds must be"),
        "kind": (lambda m: {**m, "kind": "ospace-mystery"}, None, None, "unknown detector kind 'ospace-mystery'"),
        "index": (None, lambda a: {**a, "left": a["left"] + 10 ** 6}, None, "tree arrays are inconsistent"),
        "missing": (None, lambda a: {k: v for k, v in a.items() if k != "roots"}, None, "bad tree arrays"),
        "extra": (None, None, "notes.txt", r"entries differ from the manifest \(extra \['notes.txt'\]"),
        "params": (lambda m: {**m, "params": {**m["params"], "colour": "red"}}, None, None, "bad detector parameters"),
    }
    for name, (man, arr, extra, message) in cases.items():
        path = _rewrite(good, tmp_path / f"{name}.npz", man, arr, extra)
        with pytest.raises(CheckpointError, match=message):
            ospace_lib.load(path)
    # a shape that disagrees with the manifest
    bad = tmp_path / "shape.npz"
    with zipfile.ZipFile(good) as src, zipfile.ZipFile(bad, "w") as dst:
        for name in src.namelist():
            data = src.read(name)
            if name == "manifest.json":
                m = json.loads(data)
                m["arrays"]["roots"]["shape"] = [1]
                data = json.dumps(m).encode()
            dst.writestr(name, data)
    with pytest.raises(CheckpointError, match="array 'roots' is int64"):
        ospace_lib.load(bad)
    # heatmap checkpoints: a weight of the wrong shape
    hm = ospace_lib.pretrained("anyroom").save(tmp_path / "hm.npz")
    broken = _rewrite(hm, tmp_path / "hm-broken.npz",
                      arrays=lambda a: {**a, "net/head.0.bias": np.zeros(3, np.float32)})
    with pytest.raises(CheckpointError, match="not a consistent heatmap checkpoint"):
        ospace_lib.load(broken)


def test_manifest_fields_of_the_wrong_type_are_refused_naming_the_file(tmp_path):
    """Every field a detector rebuilds itself from, given the wrong type or a value out of
    range, ends in a CheckpointError that names the file (never a TypeError or a
    detector that loads and predicts nothing; DANTE's cases are in test_dante)."""
    aff = ospace_lib.pretrained("affinity").save(tmp_path / "aff.npz")
    hm = ospace_lib.pretrained("anyroom").save(tmp_path / "hm.npz")
    n = len(read_checkpoint(aff)[1]["left"])
    cases = [
        (aff, lambda m: {**m, "features": 5}, None, "TypeError"),
        (aff, lambda m: {**m, "forest": []}, None, "AttributeError"),
        (aff, lambda m: {**m, "history": None}, None, "history must be a mapping"),
        (aff, lambda m: {**m, "T": "0.5"}, None, "T must be"),
        (aff, lambda m: {**m, "params": {**m["params"], "stride": -1}}, None, "stride"),
        # a child that points back to its parent: a loop, not a tree
        (aff, None, lambda a: {**a, "left": np.where(np.arange(n) == 1, 0, a["left"])}, "tree arrays are inconsistent"),
        (hm, lambda m: {**m, "config": [1]}, None, "config must be a mapping"),
        (hm, lambda m: {**m, "max_people": "x"}, None, "max_people must be"),
        (hm, lambda m: {**m, "D": -1}, None, "D must be a positive number"),
        (hm, None, lambda a: {**a, "normalizer/std": np.zeros_like(a["normalizer/std"])}, "must be positive"),
        (hm, None, lambda a: {**a, "net/head.0.bias": np.full_like(a["net/head.0.bias"], np.nan)}, "not finite"),
        # fields that loaded before and then predicted nothing, or failed only at prediction
        (aff, lambda m: {**m, "forest": {**m["forest"], "depth": 3}}, None, "the forest's depth is 3, its trees' 17"),
        (aff, lambda m: {**m, "forest": {**m["forest"], "depth": True}}, None, "depth must be a whole number"),
        (aff, None, lambda a: {**a, "value": a["value"].astype(np.uint8)}, r"wrong type: value \(uint8\)"),
        (aff, None, lambda a: {**a, "feature": a["feature"] > 0}, r"wrong type: feature \(bool\)"),
        (hm, lambda m: {**m, "decoders": {T: {**d, "threshold": float("nan")} for T, d in m["decoders"].items()}},
         None, "decoder threshold must be a finite number"),
        (hm, lambda m: {**m, "decoders": {T: {**d, "refine": "no"} for T, d in m["decoders"].items()}},
         None, "decoder refine must be True or False"),
        (hm, lambda m: {**m, "grid": {**m["grid"], "cell": m["grid"]["cell"] / 2}}, None, "cells, the network's heatmap"),
        (hm, lambda m: {**m, "max_people": 10 ** 9}, None, "max_people must be a whole number from 1 to 4096"),
        (hm, lambda m: {**m, "net_config": {**m["net_config"], "hidden": 200_000}}, None,
         r"net_config describes a network of about 4.1e\+08 weights"),
        (hm, None, lambda a: {**a, "normalizer/mean": a["normalizer/mean"][:1]}, "one number for x and one for y"),
        (hm, None, lambda a: {**a, "net/head.0.bias": a["net/head.0.bias"].astype(np.int64)},
         "is int64; a heatmap checkpoint holds floats"),
        (hm, None, lambda a: {**a, "room_vector/none": np.zeros(3, np.float32)},
         r"arrays \['room_vector/none'\] are not part of a heatmap detector"),
    ]
    for k, (src, man, arr, message) in enumerate(cases):
        path = _rewrite(src, tmp_path / f"case{k}.npz", man, arr)
        for loader in (ospace_lib.load, type(ospace_lib.load(src)).load):
            with pytest.raises(CheckpointError, match=f"case{k}.npz: .*{message}"):
                loader(path)


def test_a_damaged_entry_is_refused_naming_the_file(tmp_path):
    """One flipped byte inside an array (the zip's CRC no longer matches) or the manifest."""
    good = ospace_lib.pretrained("affinity").save(tmp_path / "good.npz")
    data = good.read_bytes()
    for entry in ("right.npy", "manifest.json"):
        with zipfile.ZipFile(good) as z:
            info = z.getinfo(entry)
        # the entry's data start after its 30-byte local header, name and extra field
        start = info.header_offset + 30 + len(info.filename) + len(info.extra)
        at = start + info.compress_size // 2
        bad = tmp_path / f"flip-{entry}.npz"
        bad.write_bytes(data[:at] + bytes([data[at] ^ 0xFF]) + data[at + 1:])
        with pytest.raises(CheckpointError, match=f"flip-{entry}.npz: a damaged checkpoint"):
            ospace_lib.load(bad)


def _repack(src, dst, *, entries=None, compression=zipfile.ZIP_STORED, twice=()):
    """``src``'s entries written again to ``dst``; ``entries`` maps a name to its new bytes."""
    with zipfile.ZipFile(src) as z:
        data = {n: z.read(n) for n in z.namelist()}
    data.update(entries or {})
    with zipfile.ZipFile(dst, "w", compression=compression) as z:
        for n, b in data.items():
            z.writestr(n, b)
        for n in twice:
            with pytest.warns(UserWarning, match="Duplicate name"):
                z.writestr(n, data[n])
    return dst


def test_an_archive_is_checked_before_anything_is_unpacked(tmp_path):
    """A few kilobytes must not unpack into gigabytes, and an entry zipfile cannot read
    (another packing, a repeated name) is refused naming the file, never a raw error."""
    good = ospace_lib.pretrained("affinity").save(tmp_path / "good.npz")
    with zipfile.ZipFile(good) as z:
        manifest = json.loads(z.read("manifest.json"))
    padded = json.dumps({**manifest, "padding": " " * (2 << 20)}).encode()      # deflates to a few kB
    bomb = _repack(good, tmp_path / "bomb.npz", entries={"manifest.json": padded}, compression=zipfile.ZIP_DEFLATED)
    assert bomb.stat().st_size < 400_000
    # an array whose header, and manifest, declare a terabyte, in a few bytes
    buf = io.BytesIO()
    np.lib.format.write_array_header_1_0(buf, {"descr": "<f8", "fortran_order": False, "shape": (10 ** 11,)})
    huge_m = {**manifest, "arrays": {**manifest["arrays"], "value": {"dtype": "float64", "shape": [10 ** 11]}}}
    huge = _repack(good, tmp_path / "huge.npz", entries={"value.npy": buf.getvalue() + bytes(64),
                                                         "manifest.json": json.dumps(huge_m).encode()})
    # the header alone disagrees with the manifest: refused before its data are read
    liar = io.BytesIO()
    n = manifest["arrays"]["value"]["shape"][0]
    np.lib.format.write_array_header_1_0(liar, {"descr": "<f8", "fortran_order": False, "shape": (n // 2, 2)})
    liar = _repack(good, tmp_path / "liar.npz", entries={"value.npy": liar.getvalue() + bytes(8 * n)})
    deep = _repack(good, tmp_path / "deep.npz", entries={"manifest.json": b"[" * 100_000 + b"]" * 100_000})
    cases = [(bomb, r"manifest.json would unpack to 209\d{4} bytes, more than 1048576"),
             (huge, r"array 'value': the manifest's float64 \[100000000000\] is more than its entry holds"),
             (liar, rf"array 'value' is float64 \[{n // 2}, 2\], the manifest says float64 \[{n}\]"),
             (deep, "manifest.json nests deeper than a manifest does"),
             (_repack(good, tmp_path / "lzma.npz", compression=zipfile.ZIP_LZMA),
              "entry 'manifest.json' is packed by zip method 14"),
             (_repack(good, tmp_path / "twice.npz", twice=["manifest.json"]),
              r"archive entries \['manifest.json'\] appear more than once")]
    for path, message in cases:
        with pytest.raises(CheckpointError, match=f"{path.name}: {message}"):
            ospace_lib.load(path)
    fifo = tmp_path / "fifo.npz"
    os.mkfifo(fifo)
    with pytest.raises(CheckpointError, match="fifo.npz: not a regular file"):
        ospace_lib.load(fifo)


def test_no_object_arrays_can_be_written(tmp_path):
    with pytest.raises(TypeError, match="cannot go in a checkpoint"):
        write_checkpoint(tmp_path / "x.npz", "ospace-affinity", {}, {"a": np.array([object()])})


@pytest.mark.parametrize("name", sorted(WEIGHTS))
def test_registry_entries_match_their_files_and_the_report(name):
    w = WEIGHTS[name]
    assert w.path.is_file(), w.path
    assert hashlib.sha256(w.path.read_bytes()).hexdigest() == w.sha256
    assert read_checkpoint(w.path)[0]["kind"] == w.kind
    results = json.loads((ROOT / "reports" / "results.json").read_text())["experiments"]
    put = {"affinity": "beyond-affinity", "anyroom": "beyond-anyroom"}[name]
    for key, f1 in w.f1.items():
        ds, split, part = key.split(" ")
        for T, v in f1.items():
            entry = next(e for e in results if e["name"] == put + ("" if T == "2/3" else "-T1")
                         and e["dataset"] == ds and e["split"] == split and e["part"] == part)
            assert round(entry[f"T={T}"]["f1"], 3) == v, (key, T)


def test_registry_refuses_a_changed_file(tmp_path, monkeypatch):
    import ospace_lib.registry as reg

    copy = tmp_path / "affinity.npz"
    data = bytearray(WEIGHTS["affinity"].path.read_bytes())
    data[len(data) // 2] ^= 0xFF                     # one byte of one tree array changed
    copy.write_bytes(bytes(data))
    monkeypatch.setattr(reg, "PRETRAINED_DIR", tmp_path)
    with pytest.raises(CheckpointError, match="SHA-256 .* is not the registered"):
        reg.pretrained("affinity")
    with pytest.raises(ValueError, match="no pretrained detector 'mystery'"):
        reg.pretrained("mystery")


def test_pretrained_loads_the_bytes_it_checked(tmp_path, monkeypatch):
    """A file changed between the SHA-256 check and the load is never what gets loaded:
    the check and the load share one read of the file."""
    import ospace_lib.registry as reg

    good = WEIGHTS["affinity"].path.read_bytes()
    copy = tmp_path / "affinity.npz"
    copy.write_bytes(good)
    monkeypatch.setattr(reg, "PRETRAINED_DIR", tmp_path)
    real_read = Path.read_bytes

    def read_then_swap(self):
        data = real_read(self)
        if self == copy:          # someone swaps the file right after it was read and checked
            self.write_bytes(b"PK\x03\x04 not a checkpoint at all")
        return data
    monkeypatch.setattr(Path, "read_bytes", read_then_swap)
    det = reg.pretrained("affinity")
    assert copy.read_bytes() != good                 # the file on disk is now the swapped one
    assert det.predict([[0, 0], [1.2, 0]], [0.0, np.pi]).groups == [[0, 1]]


def test_pretrained_takes_a_T():
    det = ospace_lib.pretrained("affinity", T="1")
    assert det.T == "1" and ospace_lib.pretrained().T == "2/3"


def test_a_checkpoint_that_cannot_be_written_names_its_file_and_leaves_nothing(tmp_path, monkeypatch):
    from ospace_lib.checkpoint import write_checkpoint

    with pytest.raises(IsADirectoryError, match=r"is a folder; give the checkpoint's file name"):
        write_checkpoint(tmp_path, "test", {}, {"a": np.zeros(2)})
    real = zipfile.ZipFile.writestr

    def full_disk(self, *a, **k):
        raise OSError(28, "No space left on device")
    monkeypatch.setattr(zipfile.ZipFile, "writestr", full_disk)
    target = tmp_path / "d.npz"
    with pytest.raises(OSError, match=rf"^{target}: cannot write the checkpoint \(No space left on device\)"):
        write_checkpoint(target, "test", {}, {"a": np.zeros(2)})
    monkeypatch.setattr(zipfile.ZipFile, "writestr", real)
    assert sorted(p.name for p in tmp_path.iterdir()) == []                  # no .tmp left behind


def test_a_checkpoint_is_written_through_a_link_and_never_over_a_device(tmp_path):
    """Written as root, replacing a path's entry would replace a device (``/dev/full``)
    or a link (``/dev/stdout``) with a plain file: a link's target gets the checkpoint,
    and anything not a regular file is refused."""
    import os

    from ospace_lib.checkpoint import write_checkpoint

    real, link = tmp_path / "real.npz", tmp_path / "link.npz"
    real.write_bytes(b"old")
    link.symlink_to(real)
    write_checkpoint(link, "test", {}, {"a": np.zeros(2)})
    assert link.is_symlink() and zipfile.is_zipfile(real)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["link.npz", "real.npz"]
    fifo = tmp_path / "pipe"
    os.mkfifo(fifo)
    with pytest.raises(OSError, match=rf"^{fifo}: not a regular file"):
        write_checkpoint(fifo, "test", {}, {"a": np.zeros(2)})
    assert not fifo.is_file() and fifo.exists()


def test_a_network_too_large_to_load_is_not_saved(tmp_path, monkeypatch):
    from ospace_lib import detector as D

    det = ospace_lib.pretrained("anyroom")
    monkeypatch.setattr(D, "MAX_WEIGHTS", 1000)
    with pytest.raises(ValueError, match=r"big.npz: a network of 2.7e\+06 weights cannot go in a checkpoint"):
        det.save(tmp_path / "big.npz")
    assert not (tmp_path / "big.npz").exists()
