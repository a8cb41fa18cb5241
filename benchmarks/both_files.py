"""The pair model trained on both Cocktail Party files: the same frames twice, with two
estimates of everyone's orientation.

Cocktail Party's annotations come in two files whose positions agree and whose orientations
do not (median 25° apart; ``orientation_files.py``). Training on the fold's Cocktail Party
frames from both files gives the trees each group seen through two orientation estimates: a
real, not simulated, perturbation of the one input the files disagree on. Validation and
test frames stay those of ``--file`` alone.

Judged as every fold variant is (lesson 10's bar: the five folds' mean *validation* F1 up by
at least 0.01 at both T), under ``--protocol``; the test blocks are printed beside, not used
to choose.

    python benchmarks/both_files.py [--file dsutils/CocktailParty] [--protocol cv5-dante] [--seed 0]

Under a minute a run on the AMD machine (the features cached), seed 0:

    file, protocol         model         validation       test             test, one detection
    DS_utils, DANTE's      put forward   0.878 / 0.716    0.826 / 0.736    0.877 / 0.736
                           both files    0.871 / 0.721    0.835 / 0.676    0.839 / 0.676
    .mat, ours             put forward   0.879 / 0.695    0.830 / 0.610    0.845 / 0.610
                           both files    0.866 / 0.684    0.828 / 0.618    0.841 / 0.618

Validation does not rise at both T under either protocol, so it is not put forward: the
second file's orientations add noise to the trees' view of the first's, as the tracked
frames around each annotation did (``dense_labels.py``).
"""

import argparse
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))


def main():
    from _folds import fold_data, fold_scores
    from ospace_lib.beyond.affinity import AffinityDetector, FeatureCache
    from ospace_lib.datasets import load_dataset
    from ospace_lib.experiments import beyond as B

    ap = argparse.ArgumentParser()
    ap.add_argument("--file", default="dsutils/CocktailParty", help="the file validated and tested on")
    ap.add_argument("--protocol", default="cv5-dante", choices=("cv5", "cv5-dante"))
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args()
    data, ds, fold_sets = fold_data(args.file)
    other = load_dataset("CocktailParty" if args.file != "CocktailParty" else "dsutils/CocktailParty")
    if len(other) != len(ds):
        raise SystemExit(f"the two files have {len(ds)} and {len(other)} annotated frames; they must match")
    cache = FeatureCache()

    def fit(split):
        tr, va = B._pair_training(fold_sets, cp_split=split)
        twin = B._parts(other, split)[0]
        return {"put forward": AffinityDetector(seed=args.seed).fit(tr, va, cache=cache),
                "both files": AffinityDetector(seed=args.seed).fit(tr + twin, va, cache=cache)}

    rows = fold_scores(ds, args.protocol, fit, cache)
    print(f"{args.file}, {args.protocol}, seed {args.seed}: F1 T=2/3 / T=1 (each T on its cut), "
          "then T=2/3 on the T=1 cut")
    for label, r in rows.items():
        v, t = r["validation"], r["test"]
        print(f"  {label:<12} validation {v[0]:.3f} / {v[1]:.3f} ({v[2]:.3f})   test {t[0]:.3f} / {t[1]:.3f} "
              f"({t[2]:.3f})   test folds at T=2/3 " + " ".join(f"{f[0]:.3f}" for f in r["test_folds"]), flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
