"""Every run behind ``reports/``: named splits (:mod:`~ospace_lib.experiments.splits`), the
paper's experiments and the report (:mod:`~ospace_lib.experiments.reproduce`), the
``beyond-`` runs (:mod:`~ospace_lib.experiments.beyond`) and the report's figures
(:mod:`~ospace_lib.experiments.figures`). Detectors live elsewhere; nothing here is
imported by them.
"""
