"""A second pair model that reads the first one's whole frame (stacked, "auto-context").

The bounds of ``fold_bounds.py`` say that each frame's linkage tree is nearly right and
that the right cut moves from frame to frame. A pair's probability is computed from that
pair's features alone; what the other pairs of the frame say about it is used only by
average linkage. Here a second classifier (the same boosted trees) reads, beside the
pair's own features, what the first model says of the rest of the frame:

* the pair's first-stage probability, and the level at which average linkage of the
  first stage's probabilities joins the two (their cophenetic similarity);
* the strongest path through a third person (max over k of min(p_ik, p_kj)), the sum
  of p_ik * p_jk, and how many third people both are likely (> 0.5) with;
* the pair's probability less each one's best probability with anyone else (the smaller
  and the larger of the two), and each one's rank of the other (the better and worse);
* the frame's mean and largest pair probability;
* the geometry of the two people's first-stage groups at the cut of 0.5 put together:
  the size of the union, how far its members' o-space proposals (0.7 m ahead) lie from
  their mean on average, and how squarely its worst member faces that mean; and the
  same spread less the mean of the two groups' own spreads (what joining them costs).

The first stage's probabilities of the training frames are cross-fitted (each half of
the training frames, runs of 8 in order, scored by trees trained on the other half), so
the second model sees first-stage outputs of frames they did not train on;
validation and test frames are scored by the first stage trained on every training frame.

Judged as ``fold_bounds.py`` judges cut rules, on validation frames alone: each fold's
Cocktail Party validation block split into two halves (alternate runs of 8 frames), each
T's cut chosen on the other datasets' validation frames and one half and scored on the
other half, both ways; then with one detection (the T=1 cut scored at both T, as DANTE's
authors score). The test blocks (cuts tuned on every validation frame) are printed
beside, not used to choose.

``--newroom`` scores both stages on the leave-one-dataset-out protocol instead (zero-shot,
every frame of the room left out, each stage's cuts tuned on the kept datasets'
validation frames), the criterion every training variant is chosen by: the second stage
reads ranks and margins, which might carry to a new room better than the probabilities
themselves.

    python benchmarks/relational_stage.py [--file NAME] [--protocol cv5|cv5-dante] [--newroom] [--json out.json]

Not a test: about 2.5 minutes for the folds, 2 minutes with ``--newroom`` (on the AMD
machine). Measured there, F1 T=2/3 / T=1, means of the five folds (nested validation,
then the test blocks; each with a cut per T, then with one detection):

    DANTE's file and protocol      nested validation                  test
      first stage (put forward)    0.878 / 0.713 | 0.854 / 0.713      0.826 / 0.736 | 0.877 / 0.736
      second stage                 0.853 / 0.689 | 0.859 / 0.689      0.862 / 0.699 | 0.871 / 0.699
    the .mat, our protocol
      first stage (put forward)    0.869 / 0.689 | 0.873 / 0.689      0.830 / 0.610 | 0.845 / 0.610
      second stage                 0.860 / 0.669 | 0.861 / 0.669      0.854 / 0.618 | 0.854 / 0.618
    leave one dataset out (--newroom), zero-shot mean of the four
      first stage (put forward)    0.805 / 0.549
      second stage                 0.781 / 0.545  (Cocktail Party 0.676 / 0.350 against 0.763 / 0.394)

The second stage is below the first on validation under both protocols, at both T, and in
new rooms; on the test blocks it mends fold 3 at T=2/3 once more (0.746 against 0.574 on
DANTE's file) and loses at T=1. What the rest of the frame says through the first
stage's outputs is what average linkage already reads, so it is not put forward.
"""

import argparse
import json
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

STRIDE = 0.7
RELATIONAL = ("p", "cophenetic", "path", "common_sum", "common_n", "relative_min", "relative_max",
              "rank_best", "rank_worst", "frame_mean", "frame_max", "union_size", "union_spread",
              "union_facing", "join_cost")


def relational_rows(frame, prob):
    """The :data:`RELATIONAL` columns of every pair of ``frame`` (triu order) from its
    first-stage pair probabilities ``prob``."""
    import numpy as np

    from ospace_lib.beyond.linkage import cut_path, linkage_path

    P = frame.n_people
    i, j = np.triu_indices(P, 1)
    M = np.zeros((P, P))
    M[i, j] = M[j, i] = prob
    # cophenetic similarity: the mean probability of the merge that joins i and j
    coph = np.zeros((P, P))
    members = {a: [a] for a in range(P)}
    for level, a, b in linkage_path(P, prob):
        for x in members[a]:
            for y in members[b]:
                coph[x, y] = coph[y, x] = level
        members[a] += members.pop(b)
    third = np.ones((len(i), P), dtype=bool)
    third[np.arange(len(i)), i] = False
    third[np.arange(len(i)), j] = False
    mi, mj = M[i], M[j]                                   # (pairs, P)
    path = np.where(third, np.minimum(mi, mj), 0).max(axis=1) if P > 2 else np.zeros(len(i))
    common = np.where(third, mi * mj, 0).sum(axis=1)
    common_n = np.where(third, (mi > 0.5) & (mj > 0.5), False).sum(axis=1)
    other_i = np.where(third, mi, 0).max(axis=1) if P > 2 else np.zeros(len(i))
    other_j = np.where(third, mj, 0).max(axis=1) if P > 2 else np.zeros(len(i))
    rel = np.stack([prob - other_i, prob - other_j], axis=1)
    order = np.argsort(np.argsort(-M, axis=1, kind="stable"), axis=1, kind="stable")
    rank = np.stack([order[i, j], order[j, i]], axis=1)
    # first-stage groups at 0.5 and their o-space geometry
    lab = cut_path(P, linkage_path(P, prob, stop=0.5), 0.5)
    heading = np.c_[np.cos(frame.yaw), np.sin(frame.yaw)]
    prop = frame.xy + STRIDE * heading

    def geometry(mask):
        c = prop[mask].mean(axis=0)
        spread = np.linalg.norm(prop[mask] - c, axis=1).mean()
        to = c - frame.xy[mask]
        to /= np.linalg.norm(to, axis=1, keepdims=True) + 1e-9
        return spread, float((to * heading[mask]).sum(axis=1).min())

    own = {g: geometry(lab == g) for g in np.unique(lab)}
    union = np.zeros((len(i), 4))
    for q, (a, b) in enumerate(zip(i, j)):
        mask = (lab == lab[a]) | (lab == lab[b])
        spread, facing = geometry(mask)
        union[q] = (mask.sum(), spread, facing, spread - 0.5 * (own[lab[a]][0] + own[lab[b]][0]))
    return np.column_stack([prob, coph[i, j], path, common, common_n, rel.min(axis=1), rel.max(axis=1),
                            rank.min(axis=1), rank.max(axis=1), np.full(len(i), prob.mean()),
                            np.full(len(i), prob.max()), union])


class Stacked:
    """A first stage (trained on ``train``) and a second one on the cross-fitted columns."""

    def __init__(self, train, cache, seed=0):
        import numpy as np
        from sklearn.ensemble import HistGradientBoostingClassifier

        from _folds import block_halves
        from ospace_lib.beyond.affinity import AffinityDetector, pair_targets

        self.cache = cache
        train = [f for f in train if f.n_people >= 2]
        self.first = AffinityDetector(seed=seed).fit(train, cache=cache)
        oof = [None] * len(train)
        for fit_on, scored in block_halves(len(train)):
            det = AffinityDetector(seed=seed).fit([train[q] for q in fit_on], cache=cache)
            for q, p in zip(scored, det.frame_probabilities([train[q] for q in scored], cache)):
                oof[q] = p
        X = np.vstack([self._rows(f, p) for f, p in zip(train, oof)])
        y = np.concatenate([pair_targets(f) for f in train])
        self.second = HistGradientBoostingClassifier(max_iter=200, learning_rate=0.1, random_state=seed).fit(X, y)

    def _rows(self, frame, prob):
        import numpy as np

        return np.hstack([self.first._features(frame, self.cache), relational_rows(frame, prob)])

    def probabilities(self, frames):
        """``(first stage, second stage)`` pair probabilities of each frame."""
        import numpy as np

        one = self.first.frame_probabilities(frames, self.cache)
        two = [self.second.predict_proba(self._rows(f, p))[:, 1] if len(p) else np.zeros(0)
               for f, p in zip(frames, one)]
        return one, two


def main():
    import numpy as np

    from _folds import best_cuts, block_halves, cut_scores, fold_blocks, fold_data
    from ospace_lib.beyond.affinity import FeatureCache
    from ospace_lib.experiments.beyond import _pair_training

    ap = argparse.ArgumentParser()
    ap.add_argument("--file", default="CocktailParty")
    ap.add_argument("--protocol", default="cv5", choices=("cv5", "cv5-dante"))
    ap.add_argument("--newroom", action="store_true",
                    help="the leave-one-dataset-out zero-shot mean instead of the folds")
    ap.add_argument("--json", default=None)
    args = ap.parse_args()
    t0 = time.time()
    _, cp, data = fold_data(args.file)
    cache = FeatureCache()
    if args.newroom:
        return newroom(data, cache, args.json)

    def scored(frames, probs, chosen_on, their_probs):
        """:func:`cut_scores` of ``frames`` at each T's cut chosen on the pooled ``chosen_on``."""
        cut = best_cuts([chosen_on], [their_probs])
        return cut_scores(frames, probs, cut["2/3"], cut["1"])

    rows = {s: {"nested": [], "test": []} for s in ("first stage", "second stage")}
    print(f"{args.file}, {args.protocol}: nested validation (per T | one detection), test (per T | one detection)")
    for k in range(1, 6):
        split = f"{args.protocol}-fold{k}"
        train, val = _pair_training(data, cp_split=split)
        model = Stacked(train, cache)
        block, test, others = fold_blocks(cp, split, val)
        pb, po, pt = model.probabilities(block), model.probabilities(others), model.probabilities(test)
        for s, name in enumerate(rows):
            nested = [scored([block[q] for q in b], [pb[s][q] for q in b],
                             others + [block[q] for q in a], po[s] + [pb[s][q] for q in a])
                      for a, b in block_halves(len(block))]
            rows[name]["nested"].append(np.mean(nested, axis=0).tolist())
            rows[name]["test"].append(scored(test, pt[s], others + block, po[s] + pb[s]))
            n, t = rows[name]["nested"][-1], rows[name]["test"][-1]
            print(f"fold {k} {name:<13} {n[0]:.3f} / {n[1]:.3f} | {n[2]:.3f} / {n[1]:.3f}    "
                  f"{t[0]:.3f} / {t[1]:.3f} | {t[2]:.3f} / {t[1]:.3f}   ({time.time() - t0:.0f} s)", flush=True)
    out = {}
    for name, r in rows.items():
        n, t = np.mean(r["nested"], axis=0), np.mean(r["test"], axis=0)
        out[name] = {"nested": n.tolist(), "test": t.tolist(), "nested_folds": r["nested"], "test_folds": r["test"]}
        print(f"mean   {name:<13} {n[0]:.3f} / {n[1]:.3f} | {n[2]:.3f} / {n[1]:.3f}    "
              f"{t[0]:.3f} / {t[1]:.3f} | {t[2]:.3f} / {t[1]:.3f}")
    print(f"{time.time() - t0:.0f} s")
    if args.json:
        Path(args.json).write_text(json.dumps({"file": args.file, "protocol": args.protocol, **out}, indent=1))
    return 0


def newroom(data, cache, json_path=None) -> int:
    """The leave-one-dataset-out zero-shot F1 of both stages, each one's cuts tuned on the
    kept datasets' validation frames, as every training variant is chosen."""
    import numpy as np

    from _folds import best_cuts, lodo_scores
    from ospace_lib.beyond.affinity import AffinityDetector
    from ospace_lib.experiments.beyond import _pair_training

    got = {}
    for s, name in enumerate(("first stage", "second stage")):
        def fit(kept, s=s):
            train, val = _pair_training(data, kept)
            if s == 0:
                det = AffinityDetector(seed=0).fit(train, val, cache=cache)
                return [(lambda frames: det.frame_probabilities(frames, cache), det.thresholds_)]
            model = Stacked(train, cache)
            cuts = best_cuts([val], [model.probabilities(val)[1]])
            return [(lambda frames: model.probabilities(frames)[1], cuts)]

        res = lodo_scores(data, fit)
        mean = np.mean(list(res.values()), axis=0)
        got[name] = {"lodo_zero_shot": mean.tolist(), "per_dataset": res}
        print(f"{name:<13} LODO zero-shot mean {mean[0]:.3f} / {mean[1]:.3f}   "
              + " ".join(f"{n} {v[0]:.3f}/{v[1]:.3f}" for n, v in res.items()), flush=True)
    if json_path:
        Path(json_path).write_text(json.dumps(got, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
