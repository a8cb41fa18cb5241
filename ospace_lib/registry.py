"""Pretrained detectors, and loading any checkpoint: :func:`pretrained` and :func:`load`.

Each committed detector has a :class:`Weights` entry in :data:`WEIGHTS`, in the manner
of torchvision's weights: its file, the file's SHA-256 (checked before loading), the
data it was trained on and the F1 measured by ``make reproduce`` (``reports/results.json``;
a test keeps the two in step). ``make reproduce`` rebuilds the files in place, and
``python -m ospace_lib pretrain`` the pair detector into a new file; byte for byte on
machines like the one that wrote ``reports/`` (another machine's floats can round otherwise).

>>> import ospace_lib
>>> det = ospace_lib.pretrained()                      # the detector put forward
>>> det.predict([[0, 0], [1.2, 0]], [0.0, 3.1416]).groups
[[0, 1]]
"""

from __future__ import annotations

import hashlib
from dataclasses import dataclass, field
from pathlib import Path

from .checkpoint import CheckpointError, load_any

__all__ = ["Weights", "WEIGHTS", "PRETRAINED_DIR", "pretrained", "load", "load_name_or_file"]

#: Where the committed checkpoints live (inside the installed package).
PRETRAINED_DIR = Path(__file__).parent / "pretrained"

_TRAINED_ON = ("the seq80 training parts of Cocktail Party, Coffee Break Seq1 and Seq2 and SALSA (every third "
               "SALSA frame); tuned on their validation parts")


@dataclass(frozen=True)
class Weights:
    """One committed detector.

    Attributes
    ----------
    name : str
        The name :func:`pretrained` takes.
    file : str
        File name under :data:`PRETRAINED_DIR`.
    kind : str
        The checkpoint kind (its manifest's ``kind``).
    sha256 : str
        The file's SHA-256.
    trained_on : str
    f1 : dict
        ``{"<dataset> <split> <part>": {"2/3": F1, "1": F1}}``, each F1 with the decisions
        tuned for that T, as ``reports/results.json`` has it (rounded to 3 digits).
    description : str
    """

    name: str
    file: str
    kind: str
    sha256: str
    trained_on: str
    f1: dict = field(default_factory=dict)
    description: str = ""

    @property
    def path(self) -> Path:
        return PRETRAINED_DIR / self.file

    def verify(self) -> Path:
        """The file's path, once its SHA-256 is the registered one."""
        self.read()
        return self.path

    def read(self) -> bytes:
        """The file's bytes, once their SHA-256 is the registered one (:func:`pretrained`
        loads these very bytes, so a file changed after the check is never loaded)."""
        if not self.path.is_file():
            raise FileNotFoundError(f"{self.path}: the pretrained detector {self.name!r} is missing from this "
                                    "installation: reinstall the package (pip install --force-reinstall, from the wheel "
                                    "or folder it came from), or in a clone of the repository git checkout the file")
        data = self.path.read_bytes()
        digest = hashlib.sha256(data).hexdigest()
        if digest != self.sha256:
            raise CheckpointError(f"{self.path}: SHA-256 {digest} is not the registered {self.sha256} of "
                                  f"{self.name!r}; the file was changed: reinstall the package (pip install "
                                  "--force-reinstall, from the wheel or folder it came from), or in a clone of the "
                                  "repository git checkout the file (a rebuild gives the registered bytes only on machines that round floats like "
                                  "the one that built it; elsewhere load the rebuilt file with ospace_lib.load)")
        return data


#: The committed detectors, by name.
WEIGHTS = {
    "affinity": Weights(
        name="affinity", file="affinity.npz", kind="ospace-affinity",
        sha256="856890698f59811a1ed1a1c3f701f6f6416e9a47fccf72953b27cd26cc1b1632",
        trained_on=_TRAINED_ON.replace("; tuned", ", and 200 synthetic f-formation scenes "
                                       "(ospace_lib.beyond.scenes, seed 1); tuned"),
        f1={"CocktailParty seq80 test": {"2/3": 0.977, "1": 0.812},
            "CoffeeBreak/Seq1 seq80 test": {"2/3": 0.758, "1": 0.400},
            "CoffeeBreak/Seq2 seq80 test": {"2/3": 0.963, "1": 0.922},
            "SALSA seq80 test": {"2/3": 0.848, "1": 0.695}},
        description="The detector put forward (beyond-affinity): gradient-boosted trees score every pair of "
                    "people, average linkage cuts them into groups. Any room, any floor frame; no room map. "
                    "In a new room: det.calibrate(frames) picks the cut from unlabelled frames, "
                    "det.adapt(frames) from a few labelled ones (both return a new detector)."),
    "anyroom": Weights(
        name="anyroom", file="anyroom.npz", kind="ospace-heatmap",
        sha256="5d97730dd6e13b7ebcfd8d988117fcbc714a096a0fa505d0709a5ad276d5fb4d",
        trained_on=_TRAINED_ON,
        f1={"CocktailParty seq80 test": {"2/3": 0.802, "1": 0.453},
            "CoffeeBreak/Seq1 seq80 test": {"2/3": 0.377, "1": 0.215},
            "CoffeeBreak/Seq2 seq80 test": {"2/3": 0.486, "1": 0.443},
            "SALSA seq80 test": {"2/3": 0.549, "1": 0.243}},
        description="The paper's o-space heatmap network on a 16 m grid centred on the people "
                    "(beyond-anyroom), with a per-person head; returns the heatmap in extras."),
}


def load(path):
    """The detector in a checkpoint of any kind (nothing in the file is executed).

    Parameters
    ----------
    path : str or Path
        A file written by a detector's ``save`` (``train``, ``pretrain``, ``reproduce``).

    Raises
    ------
    FileNotFoundError
    CheckpointError
        If the file is not a checkpoint of this release (old pickles included), or its
        kind is unknown.
    """
    return load_any(path)


def pretrained(name: str = "affinity", *, T=None, calibrate_on=None):
    """A committed detector, its file checked against the registry first.

    Parameters
    ----------
    name : {"affinity", "anyroom"}
        See :data:`WEIGHTS`. ``"affinity"`` (default) is the detector put forward.
    T : {"2/3", "1"}, optional
        The match threshold its decisions should be tuned for (default ``"2/3"``).
    calibrate_on : sequence of Frame, optional
        Frames of the room the detector will work in, labels not needed: its cuts are
        then chosen from them (``det.calibrate(frames)``, the label-free rule that beat
        the trained cut when each dataset was left out of training: mean F1 0.829 / 0.590
        against 0.805 / 0.549). The more frames the better: chosen from each frame
        alone the rule gains nothing (0.804 / 0.557), from every frame seen so far it
        gives 0.822 / 0.576 (``benchmarks/newroom_bounds.py``, section 5), which
        ``GroupTracker(det, calibrate=True)`` does frame by frame
        (:class:`~ospace_lib.beyond.adapt.OnlineCalibration`). Without them the cuts are those
        tuned on the training datasets' validation frames. Deterministic either way.
    """
    if name not in WEIGHTS:
        raise ValueError(f"no pretrained detector {name!r}; have {sorted(WEIGHTS)}")
    w = WEIGHTS[name]
    det = load_any(w.path, data=w.read())
    if calibrate_on is not None:
        if not hasattr(det, "calibrate"):
            raise ValueError(f"calibrate_on: the pretrained detector {name!r} has no cut to calibrate "
                             "(only 'affinity' does)")
        det = det.calibrate(calibrate_on)
    if T is not None:
        det.T = T
    return det


def load_name_or_file(model: str):
    """The detector a command line names: the checkpoint file ``model`` when it exists,
    else ``pretrained(model)`` for a registered name; neither is a FileNotFoundError that
    lists the registered names."""
    if Path(model).exists():
        return load(model)
    if model in WEIGHTS:
        return pretrained(model)
    raise FileNotFoundError(f"{model}: no such checkpoint file, nor a pretrained name ({', '.join(sorted(WEIGHTS))})")
