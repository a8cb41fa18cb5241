"""ospace_lib: conversational group detection through o-space heatmaps.

The pipeline, in the order of the notebooks: :mod:`~ospace_lib.datasets` (frames and
groups), :mod:`~ospace_lib.metrics` (the standard score), :mod:`~ospace_lib.baselines`
(GCFF), then the paper's model (:mod:`~ospace_lib.model`, :mod:`~ospace_lib.train`,
:mod:`~ospace_lib.decode`) and, beyond it, :mod:`~ospace_lib.anyroom` (a heatmap for
rooms of any size) and :mod:`~ospace_lib.affinity` (learned pair affinities, the detector
put forward). A trained heatmap detector is a :class:`GroupDetector`; the pair-affinity
one an :class:`AffinityDetector` (``GroupDetector.load`` reads both).
"""

from .datasets import Dataset, DatasetError, Frame, find_dataset, load_dataset, seq_split, sequential_folds
from .beyond.affinity import AffinityDetector
from .detector import GroupDetector
from .metrics import f1_at, score_both, score_frames

__version__ = "0.1.0"

__all__ = [
    "Dataset", "DatasetError", "Frame", "find_dataset", "load_dataset", "seq_split",
    "sequential_folds", "f1_at", "score_both", "score_frames", "GroupDetector", "AffinityDetector",
]
