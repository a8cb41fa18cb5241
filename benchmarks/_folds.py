"""Set-up shared by the benchmarks that run the pair model on DANTE's folds (a helper
module, not a benchmark itself)."""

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
    ds = load_dataset(file)
    return data, ds, dict(data, CocktailParty=ds)
