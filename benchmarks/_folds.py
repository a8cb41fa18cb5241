"""Set-up and scoring shared by the benchmarks that run the pair model on the five folds
(a helper module, not a benchmark itself)."""

import argparse
import warnings


def fold_arguments(default_file: str) -> argparse.Namespace:
    """``--file`` (which Cocktail Party file the folds read, default ``default_file``) and
    ``--json`` (where to write the numbers)."""
    ap = argparse.ArgumentParser()
    ap.add_argument("--file", default=default_file)
    ap.add_argument("--json", default=None)
    return ap.parse_args()


def fold_data(file: str):
    """Every dataset as the pair model reads it, with Cocktail Party's frames from
    ``file``: ``(the datasets by name, the Cocktail Party dataset read from file, the
    datasets with that one in Cocktail Party's place)``. Unit warnings are silenced."""
    from ospace_lib.datasets import load_dataset
    from ospace_lib.experiments import beyond as B

    warnings.filterwarnings("ignore", category=UserWarning)
    data = {n: load_dataset(n) for n in B.ALL_DATASETS}
    ds = data[file] if file in data else load_dataset(file)   # the .mat itself: read once
    return data, ds, dict(data, CocktailParty=ds)


def cut_scores(frames, probabilities, cut23: float, cut1: float) -> list:
    """F1 of ``frames`` cut from their pair ``probabilities`` (average linkage once a
    frame): ``[T=2/3 on cut23, T=1 on cut1, T=2/3 on cut1]``, the last as DANTE's authors
    score one detection."""
    from ospace_lib.beyond.adapt import sweep_cuts
    from ospace_lib.metrics import score_both

    g = sweep_cuts(frames, probabilities, sorted({cut23, cut1}))
    truth = [f.groups for f in frames]
    a, b = score_both(truth, g[cut23]), score_both(truth, g[cut1])
    return [a["T=2/3"].f1, b["T=1"].f1, b["T=2/3"].f1]
