"""Beyond the paper: detectors the paper does not have.

* :mod:`~ospace_lib.beyond.anyroom`: the paper's heatmap network on a grid that moves with
  the people, trained on every dataset, for rooms of any size;
* :mod:`~ospace_lib.beyond.affinity`: groups from learned pair affinities (the detector
  put forward).

They build on the paper's pipeline (the modules at the top of :mod:`ospace_lib`); the
pipeline never imports them.
"""
