"""Pair features rounded before the trees see them: does that make the pair detector
independent of which way the floor's axes point, and what does it cost?

``benchmarks/rotation.py`` found the committed pair detector's groups changing when a
Coffee Break frame is turned about the origin (up to 6 of Seq1's 45 frames). Coffee
Break's orientations are quarter turns, so the cosine of two people's right angle
(``relative_orientation``) is rounding noise, 6e-17 in the file and a few times 1e-16 once
turned, and the boosted trees learned split thresholds between such values (16 of that
feature's, 3 of ``facing_sum``'s, under 1e-9 in magnitude). Rounding every feature to
``--decimals`` places (default 9: a nanometre, a billionth of a cosine) in training and
prediction leaves no such split to learn.

The variant is the put-forward recipe with :func:`ospace_lib.beyond.affinity._pair_rows`
rounded (patched here; the library is unchanged). Both are trained here, side by side,
and scored by what chooses a variant: the leave-one-dataset-out zero-shot mean, and the
five folds' validation blocks (our protocol, the ``.mat`` file); then, reported and not
used to choose, the paper's test frames and the five folds' test blocks; and for the
model trained on every dataset (as the committed one is), the frames changed by turning
every annotated frame by 0.3, pi/2, 2 and pi rad.

    python benchmarks/feature_resolution.py [--decimals 9] [--json out.json]

Not a test: about six minutes on the 2-core CPU.

Measured on the AMD machine (``OMP_NUM_THREADS=1``; F1 T=2/3 / T=1):

    variant            LODO zero-shot mean  folds, validation  folds, test    paper test     turned: most frames changed (CP, Seq1, Seq2, SALSA)
    put forward        0.805 / 0.549        0.879 / 0.695      0.830 / 0.610  0.976 / 0.805  0, 6, 2, 1
    rounded, 9 places  0.797 / 0.545        0.883 / 0.687      0.850 / 0.630  0.976 / 0.805  0, 0, 0, 0

Rounded, no turn changes any group on any dataset. But the leave-one-dataset-out mean, the
criterion every training variant is chosen by, falls at both T (by 0.008 / 0.004: within
what one seed's rounding moves, yet not a gain), and the folds' validation blocks trade
T=1 for T=2/3, so the variant is not put forward. The next change of the recipe that moves
the reported numbers anyway is the time to take it: it costs nothing on the paper's test
frames and removes a dependence on rounding noise.
"""

import argparse
import json
import sys
import warnings
from contextlib import contextmanager
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

DATASETS = ("CocktailParty", "CoffeeBreak/Seq1", "CoffeeBreak/Seq2", "SALSA")


@contextmanager
def rounded_features(decimals):
    """While inside, every pair feature row is rounded to ``decimals`` places (None: as it is)."""
    import numpy as np

    from ospace_lib.beyond import affinity

    plain = affinity._pair_rows
    if decimals is not None:
        affinity._pair_rows = lambda *a, **k: np.round(plain(*a, **k), decimals)
    try:
        yield
    finally:
        affinity._pair_rows = plain


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--decimals", type=int, default=9)
    ap.add_argument("--json", type=Path, default=None)
    args = ap.parse_args(argv)
    warnings.simplefilter("ignore")
    import numpy as np

    from _folds import f1s, fold_scores, lodo_scores
    from _invariance import changed_and_f1
    from ospace_lib.beyond.affinity import AffinityDetector, FeatureCache
    from ospace_lib.datasets import load_dataset
    from ospace_lib.experiments import beyond as B
    from ospace_lib.experiments.splits import part_frames, split_parts
    from rotation import ANGLES, turned

    data = {n: load_dataset(n) for n in B.ALL_DATASETS}
    mat = data["CocktailParty"]
    paper_test = part_frames(mat, split_parts(len(mat), "seq80")["test"])   # the paper's test frames
    out = {"decimals": args.decimals}
    for label, decimals in (("put forward", None), (f"rounded to {args.decimals} places", args.decimals)):
        cache = FeatureCache()
        row = {}
        with rounded_features(decimals):
            def lodo_fit(kept):
                det = AffinityDetector(seed=0).fit(*B._pair_training(data, kept), cache=cache)
                return [(lambda frames, det=det: det.frame_probabilities(frames, cache), det.thresholds_)]

            lodo = lodo_scores(data, lodo_fit)
            row["lodo_zero_shot"] = np.mean(list(lodo.values()), axis=0).round(3).tolist()
            folds = fold_scores(mat, "cv5", lambda split: {
                label: AffinityDetector(seed=0).fit(*B._pair_training(data, cp_split=split), cache=cache)},
                cache=cache)[label]
            row["folds_validation"] = np.round(folds["validation"][:2], 3).tolist()
            row["folds_test"] = np.round(folds["test"][:2], 3).tolist()
            det = AffinityDetector(seed=0).fit(*B._pair_training(data), cache=cache)
            row["paper_test"] = np.round(f1s(paper_test, det.predict_frames(paper_test)), 3).tolist()
            turns = {f"{a:.4g}": (lambda f, a=a: turned(f, a)) for a in ANGLES}
            row["turned"] = {}
            for n in DATASETS:
                r = changed_and_f1(det, [f for f in data[n].frames if f.annotated], turns)
                row["turned"][n] = max(v["changed"] for v in r.values())
        out[label] = row
        print(f"{label}: LODO zero-shot mean {row['lodo_zero_shot']}, five folds validation "
              f"{row['folds_validation']} (test {row['folds_test']}), paper test {row['paper_test']}, "
              f"most frames changed by a turn {row['turned']}", flush=True)
    if args.json:
        args.json.write_text(json.dumps(out, indent=1) + "\n")


if __name__ == "__main__":
    main()
