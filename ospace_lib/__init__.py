"""ospace_lib: conversational group detection through o-space heatmaps.

The pipeline, in the order of the notebooks: :mod:`~ospace_lib.datasets` (frames and
groups), :mod:`~ospace_lib.metrics` (the standard score), :mod:`~ospace_lib.baselines`
(GCFF), then the paper's model (:mod:`~ospace_lib.features`, :mod:`~ospace_lib.ospace`,
:mod:`~ospace_lib.model`, :mod:`~ospace_lib.train`, :mod:`~ospace_lib.decode`,
:mod:`~ospace_lib.detector`) and, beyond it, :mod:`ospace_lib.beyond` (a heatmap for
rooms of any size, and learned pair affinities: the detector put forward).

Every detector answers one contract (:mod:`~ospace_lib.detection`): ``predict(xy, yaw)``
gives a :class:`Detection`, ``predict_frames(frames)`` each frame's groups, ``det.T``
the match threshold its decisions are tuned for. :func:`pretrained` gives a committed
detector, :func:`load` any checkpoint (every detector module registers its checkpoint kind;
the package imports them all).
"""

from .datasets import Dataset, DatasetError, Frame, find_dataset, load_dataset, seq_split, sequential_folds
from .detection import Detection, Detector
from .detector import GroupDetector
from .beyond.affinity import AffinityDetector
from .baselines.dante import DanteDetector
from .baselines.gcff import GCFF
from .metrics import f1_at, score_both, score_frames
from .registry import WEIGHTS, load, pretrained
from .validation import UnitsWarning

__version__ = "0.1.0"

__all__ = [
    "Dataset", "DatasetError", "Frame", "find_dataset", "load_dataset", "seq_split", "sequential_folds",
    "f1_at", "score_both", "score_frames", "Detection", "Detector", "GroupDetector", "AffinityDetector", "GCFF", "DanteDetector",
    "WEIGHTS", "load", "pretrained", "UnitsWarning",
]
