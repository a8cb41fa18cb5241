"""Does the decoder matter? The pair model's probabilities cut by other linkages, on DANTE's folds.

The pair detector turns its pair probabilities into groups by average linkage, cut at a
threshold tuned on validation frames. On the five folds the put-forward detector misses
0.90 / 0.76, and even each test block's best cut in hindsight only just reaches it
(``fold_bounds.py``). This asks whether another agglomerative linkage of the *same*
probabilities would do better: single, complete, weighted (WPGMA), and average linkage of
the probabilities raised to a power r (a power mean of the cross-cluster probabilities:
r > 1 leans towards single linkage, r < 1 towards complete).

For each fold of ``cv5-dante`` (Cocktail Party read from ``--file``, the DS_utils text file
by default) the put-forward recipe is trained once (every dataset, the synthetic scenes),
then for each linkage:

* **validation**: the Cocktail Party validation frames split into two halves (alternate
  runs of 8 frames), each T's cut chosen on one half and scored on the other, both ways
  (what chooses a linkage; no test frame);
* **test**: each T's cut chosen on the pooled validation frames (every dataset's and the
  fold's, as the model's own cut), scored on the test block; and both T on the T=1 cut
  (one detection, as DANTE's authors score);
* **hindsight**: the best single cut of each test block (a bound, not a result).

Cuts from 0.05 to 0.95 in steps of 0.025; average linkage here is SciPy's, which breaks
ties otherwise than the library's, so its row may differ from the report's by a little.

    python benchmarks/linkage_variants.py [--file dsutils/CocktailParty] [--json out.json]

Not a test: about five minutes on the 2-core CPU (five trainings).
"""

import json
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

import numpy as np  # noqa: E402
from _folds import fold_arguments, fold_data  # noqa: E402

CUTS = np.round(np.arange(0.05, 0.951, 0.025), 3)
LINKAGES = ("average", "single", "complete", "weighted", "power 0.5", "power 2", "power 4")


def groups(frames, probs, method: str, cut: float) -> list:
    """Each frame's groups (tuples of ids) from its pair probabilities (triu order): the
    agglomerative ``method`` on distances ``1 - p``, merges kept while their linkage
    probability is at least ``cut``."""
    from scipy.cluster.hierarchy import fcluster, linkage

    from ospace_lib.groups import labels_to_groups

    out = []
    for f, p in zip(frames, probs):
        if f.n_people < 2:
            out.append([])
            continue
        if method.startswith("power"):
            r = float(method.split()[1])
            tree, stop = linkage(1 - np.clip(p, 1e-9, 1) ** r, "average"), 1 - cut ** r
        else:
            tree, stop = linkage(1 - np.asarray(p, dtype=float), method), 1 - cut
        out.append(labels_to_groups(f.ids, fcluster(tree, stop, "distance")))
    return out


def main():
    from ospace_lib.beyond.affinity import AffinityDetector, FeatureCache
    from ospace_lib.experiments import beyond as B
    from ospace_lib.experiments.splits import part_frames, split_parts
    from ospace_lib.metrics import score_both

    args = fold_arguments(B.DSUTILS_CP)
    data, ds, with_file = fold_data(args.file)
    cache = FeatureCache()

    def f1(frames, found):
        s = score_both([f.groups for f in frames], found)
        return s["T=2/3"].f1, s["T=1"].f1

    def table(frames, probs, method):
        return {c: f1(frames, groups(frames, probs, method, c)) for c in CUTS}

    def best(tab, t):
        return max(CUTS, key=lambda c: tab[c][t])

    rows = {m: [] for m in LINKAGES}
    for k in range(1, 6):
        split = f"cv5-dante-fold{k}"
        p = split_parts(len(ds), split)
        val, test = part_frames(ds, p["val"]), list(ds.frames[p["test"]])
        tr, va = B._pair_training(with_file, cp_split=split)
        det = AffinityDetector(seed=0).fit(tr, va, cache=cache)
        pv, pt, pool = (det.frame_probabilities(fr, cache) for fr in (val, test, va))
        half = np.arange(len(val)) // 8 % 2
        for m in LINKAGES:
            cross = []
            for h in (0, 1):
                a = [r for r in range(len(val)) if half[r] == h]
                b = [r for r in range(len(val)) if half[r] != h]
                ta = table([val[r] for r in a], [pv[r] for r in a], m)
                vb, pb = [val[r] for r in b], [pv[r] for r in b]
                cross.append((f1(vb, groups(vb, pb, m, best(ta, 0)))[0], f1(vb, groups(vb, pb, m, best(ta, 1)))[1]))
            tp, tt = table(va, pool, m), table(test, pt, m)
            c23, c1 = best(tp, 0), best(tp, 1)
            rows[m].append([*np.mean(cross, axis=0), tt[c23][0], tt[c1][1], tt[c1][0],
                            max(v[0] for v in tt.values()), max(v[1] for v in tt.values())])
        print(f"fold {k} done", file=sys.stderr, flush=True)

    print(f"\n{args.file}, DANTE's protocol, seed 0; mean of five folds, F1 T=2/3 / T=1\n")
    print("| linkage | validation (cross-half) | test | test, one detection | best cut of each test block, in hindsight |")
    print("|---|---|---|---|---|")
    out = {}
    for m, r in rows.items():
        v = np.mean(r, axis=0)
        out[m] = {"validation": v[:2].tolist(), "test": v[2:4].tolist(), "test_one_detection": [v[4], v[3]],
                  "hindsight": v[5:].tolist(), "per_fold": r}
        print(f"| {m} | {v[0]:.3f} / {v[1]:.3f} | {v[2]:.3f} / {v[3]:.3f} | {v[4]:.3f} / {v[3]:.3f} | "
              f"{v[5]:.3f} / {v[6]:.3f} |")
    if args.json:
        Path(args.json).write_text(json.dumps(out, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
