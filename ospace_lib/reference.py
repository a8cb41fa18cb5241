"""Published numbers and the project's targets, in one place: code, tests and lessons read them here.

Every value is quoted from its source (named beside it); none is measured by this
library. What the library measures is in ``reports/results.json``.
"""

from __future__ import annotations

__all__ = ["PUBLISHED_GCFF", "PAPER_VAL_F1", "PAPER_TEST_DROP", "DANTE_FOLDS", "DANTE_MEAN", "FOLD_TARGET",
           "FIXED_GCFF"]

#: GCFF (Setti et al., PLoS ONE 2015), all annotated frames: (precision, recall, F1) at each T.
PUBLISHED_GCFF = {
    "CocktailParty": {"T=2/3": (0.840, 0.856, 0.848), "T=1": (0.634, 0.646, 0.640)},
    "CoffeeBreak/Seq1": {"T=2/3": (0.749, 0.793, 0.770), "T=1": (0.441, 0.461, 0.451)},
    "CoffeeBreak/Seq2": {"T=2/3": (0.913, 0.979, 0.944), "T=1": (0.711, 0.753, 0.731)},
}

#: One GCFF setting for every room: Cocktail Party's published stride (m) and mdl (m²).
FIXED_GCFF = {"stride": 0.7, "mdl": 3.0}

#: The paper (Swofford, Peruzzi & Vázquez 2018, Discussion): validation F1 of its unweighted model.
PAPER_VAL_F1 = {"T=2/3": 0.82, "T=1": 0.69}
#: ... and its test F1, "about 30 % lower".
PAPER_TEST_DROP = 0.30

#: DANTE (Swofford et al., CSCW 2020), its authors' saved results on Cocktail Party: (F1 T=2/3,
#: F1 T=1) for each of five sequential test blocks of 64 frames, under its own protocol
#: (validation sandwiching the test block, model chosen by validation F1 at T=1). The
#: results file of one fold was deleted in the last commit of the authors' repository;
#: these five come from its history.
DANTE_FOLDS = ((0.843, 0.707), (0.956, 0.797), (0.815, 0.556), (0.844, 0.723), (0.959, 0.826))
#: Their mean.
DANTE_MEAN = (0.883, 0.722)

#: The project's target for the put-forward detector on the five folds (mean F1), above DANTE.
FOLD_TARGET = {"T=2/3": 0.90, "T=1": 0.76}
