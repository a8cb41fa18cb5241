"""How far the pair model's own linkage trees could go on the five folds: bounds on the cut.

For each of Cocktail Party's five sequential folds (``cv5``: test block k, validation the
next block), the put-forward pair detector is trained as ``make reproduce`` trains it
(every dataset, the synthetic scenes, Cocktail Party without the fold's test and
validation blocks). On the fold's 64 test frames, with the average-linkage tree of each
frame left as it is, three cuts are scored (F1 at T=2/3 and T=1, means over the folds):

* **the model**: the cut chosen on the validation blocks (what the report scores);
* **one cut a block, in hindsight**: the single cut of the grid that scores best on the
  test block itself, what a perfect per-room (here: per-block) calibration could reach;
* **one cut a frame, in hindsight**: for every frame the cut of the grid that scores
  best on that frame, an upper bound of any rule that picks a cut per frame from the
  same trees;
* **one cut for both T, in hindsight**: the single cut of each block with the best
  summed F1 of the two T, scored at both: the bound for one detection a block, as DANTE's
  authors score (the report's one-detection table).

The gap between the first two says how much a better global calibration could give; the
gap to the third, how much lies in per-frame decisions.

Then, under both protocols (``cv5`` and ``cv5-dante``), six rules for choosing the cut,
compared on validation frames alone (no test frame): each Cocktail Party validation block
split into two halves (alternate runs of 8 frames), the cut chosen on one half and scored
on the other, both ways. The rules: the cut of each T chosen on the pooled validation
frames (every dataset's validation part and the fold's block: what the model does), on
the fold's Cocktail Party block alone, each of these with one cut for both T (the best
summed F1), and the label-free cut (``det.calibrate``'s rule) of the scored frames
themselves, their labels unread, ties going to the pooled rule's cut: a transductive rule
that reads the whole half (or test block) before it answers any frame of it; and the
fold's Cocktail Party frames taken as a new room: ``det.adapt`` on one half (on the test
blocks: on the whole validation block), which calibrates the probabilities as well as the
cuts. The test blocks' means of each rule are printed beside, not used to choose.

``--file dsutils/CocktailParty`` reads Cocktail Party from the DS_utils text file (the one
DANTE's authors read) instead of the GCFF ``.mat``, and ``--protocol cv5-dante`` takes
DANTE's folds for the bounds; ``--no-rules`` skips the cut-rule comparison.

Not a test: fifteen trainings, about two minutes on the AMD machine (1 min 54 s with
either file).

    python benchmarks/fold_bounds.py [--file NAME] [--protocol cv5|cv5-dante] [--no-rules] [--json out.json]
"""

import argparse
import json
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))


def main():
    import numpy as np

    from ospace_lib import load_dataset
    from ospace_lib.beyond.adapt import sweep_cuts
    from ospace_lib.beyond.affinity import AffinityDetector, FeatureCache
    from ospace_lib.experiments.beyond import ALL_DATASETS, _pair_training
    from ospace_lib.experiments.splits import split_parts
    from ospace_lib.metrics import score_both

    ap = argparse.ArgumentParser()
    ap.add_argument("--json", default=None)
    ap.add_argument("--file", default="CocktailParty", help="CocktailParty (the .mat) or dsutils/CocktailParty")
    ap.add_argument("--protocol", default="cv5", choices=("cv5", "cv5-dante"))
    ap.add_argument("--no-rules", action="store_true")
    args = ap.parse_args()
    data = {n: load_dataset(n) for n in ALL_DATASETS}
    data["CocktailParty"] = cp = load_dataset(args.file)
    cache = FeatureCache()
    cuts = AffinityDetector.CUTS
    rows = []
    print(f"{args.file}, {args.protocol}")
    print(f"{'fold':>5}{'model':>16}{'one cut a block':>18}{'one cut a frame':>18}{'one cut, both T':>18}")
    for k in range(1, 6):
        split = f"{args.protocol}-fold{k}"
        det = AffinityDetector(seed=0).fit(*_pair_training(data, cp_split=split), cache=cache)
        test = cp.frames[split_parts(len(cp), split)["test"]]
        truth = [f.groups for f in test]
        probs = det.frame_probabilities(test, cache)
        cand = sweep_cuts(test, probs, cuts)   # {cut: each frame's groups}, linkage run once a frame
        row = {"fold": k}
        scores = {c: score_both(truth, cand[c]) for c in cuts}
        both = max(cuts, key=lambda c: (scores[c]["T=2/3"].f1 + scores[c]["T=1"].f1, -abs(c - 0.5)))
        row["both_T"] = {"cut": float(both), "2/3": scores[both]["T=2/3"].f1, "1": scores[both]["T=1"].f1}
        for T in ("2/3", "1"):
            key = f"T={T}"
            model = score_both(truth, det.predict_frames(test, T=T, probabilities=probs))[key].f1
            block = {c: scores[c][key].f1 for c in cuts}
            best = max(block.values())
            frame = []
            for q, f in enumerate(test):
                frame.append(max((cand[c][q] for c in cuts), key=lambda g: score_both([f.groups], [g])[key].f1))
            row[T] = {"model": model, "cut": det.thresholds_[T], "block_best": best,
                      "block_cut": float(max(block, key=block.get)), "frame_best": score_both(truth, frame)[key].f1}
        rows.append(row)
        print(f"{k:>5}" + "".join(f"{row['2/3'][m]:>10.3f} / {row['1'][m]:.3f}" for m in ("model", "block_best", "frame_best"))
              + f"{row['both_T']['2/3']:>10.3f} / {row['both_T']['1']:.3f}", flush=True)
    mean = {T: {m: float(np.mean([r[T][m] for r in rows])) for m in ("model", "block_best", "frame_best")}
            for T in ("2/3", "1")}
    mean["both_T"] = {T: float(np.mean([r["both_T"][T] for r in rows])) for T in ("2/3", "1")}
    print(f"{'mean':>5}" + "".join(f"{mean['2/3'][m]:>10.3f} / {mean['1'][m]:.3f}" for m in ("model", "block_best", "frame_best"))
          + f"{mean['both_T']['2/3']:>10.3f} / {mean['both_T']['1']:.3f}")
    rules = None if args.no_rules else cut_rules(data, cache)
    if args.json:
        Path(args.json).write_text(json.dumps({"file": args.file, "protocol": args.protocol, "folds": rows,
                                               "mean": mean, "cut_rules": rules}, indent=1))
    return 0


RULES = ("pooled", "Cocktail Party block", "pooled, one cut", "Cocktail Party block, one cut",
         "label-free, the scored frames", "adapt on the Cocktail Party block")


def cut_rules(data, cache) -> dict:
    """The cut rules of the module docstring: nested-validation and test means, both protocols."""
    import numpy as np

    from _folds import block_halves, fold_blocks
    from ospace_lib.beyond.adapt import label_free_thresholds, sweep_cuts
    from ospace_lib.beyond.affinity import AffinityDetector
    from ospace_lib.experiments.beyond import _pair_training
    from ospace_lib.metrics import score_both

    cp = data["CocktailParty"]
    cuts = AffinityDetector.CUTS

    def table(frames, probs):
        return {t: [score_both([f.groups for f in frames], g)[f"T={T}"].f1 for T in ("2/3", "1")]
                for t, g in sweep_cuts(frames, probs, cuts).items()}

    def choose(tab):
        """Each rule's cut for (T=2/3, T=1) from one table: per T, and one for both (ties nearest 0.5)."""
        per = tuple(max(tab, key=lambda t: (round(tab[t][i], 9), -abs(t - 0.5))) for i in (0, 1))
        one = max(tab, key=lambda t: (round(sum(tab[t]), 9), -abs(t - 0.5)))
        return per, (one, one)

    def scored(tab, pair):
        return [tab[pair[0]][0], tab[pair[1]][1]]

    def label_free(det, frames, probs, prefer):
        """``det.calibrate``'s cut of the scored frames themselves (their labels unread), ties
        to ``prefer`` (the pooled rule's cut, chosen without the scored frames)."""
        feats = [det._features(f, cache) for f in frames]
        chosen, _ = label_free_thresholds(frames, probs, feats, len(det.gcff_grid), cuts,
                                          prefer={"2/3": prefer[0], "1": prefer[1]})
        return chosen["2/3"], chosen["1"]

    def adapted(det, labelled, frames):
        """``det.adapt`` on the ``labelled`` frames (the block as a new room: calibration and
        cuts), scored on ``frames`` at its own cuts."""
        ad = det.adapt(labelled, cache=cache)
        return scored(table(frames, ad.frame_probabilities(frames, cache)), (ad.thresholds_["2/3"], ad.thresholds_["1"]))

    out = {}
    print("\ncut rules, nested validation (halves of each Cocktail Party validation block) | test blocks")
    for proto in ("", "-dante"):
        got = {r: {"nested": [], "test": []} for r in RULES}
        for k in range(1, 6):
            split = f"cv5{proto}-fold{k}"
            train, val = _pair_training(data, cp_split=split)
            det = AffinityDetector(seed=0).fit(train, val, cache=cache)
            block, test, others = fold_blocks(cp, split, val)
            pb, po = det.frame_probabilities(block, cache), det.frame_probabilities(others, cache)
            for a, b in block_halves(len(block)):
                fa, pa = [block[i] for i in a], [pb[i] for i in a]
                held = table([block[i] for i in b], [pb[i] for i in b])
                for name, tab in (("pooled", table(others + fa, po + pa)), ("Cocktail Party block", table(fa, pa))):
                    per, one = choose(tab)
                    got[name]["nested"].append(scored(held, per))
                    got[name + ", one cut"]["nested"].append(scored(held, one))
                    if name == "pooled":
                        free = label_free(det, [block[i] for i in b], [pb[i] for i in b], per)
                        got[RULES[4]]["nested"].append(scored(held, free))
                got[RULES[5]]["nested"].append(adapted(det, fa, [block[i] for i in b]))
            pt = det.frame_probabilities(test, cache)
            held = table(test, pt)
            for name, tab in (("pooled", table(others + block, po + pb)), ("Cocktail Party block", table(block, pb))):
                per, one = choose(tab)
                got[name]["test"].append(scored(held, per))
                got[name + ", one cut"]["test"].append(scored(held, one))
                if name == "pooled":
                    got[RULES[4]]["test"].append(scored(held, label_free(det, test, pt, per)))
            got[RULES[5]]["test"].append(adapted(det, block, test))
        proto_name = "DANTE's" if proto else "ours"
        out[proto_name] = {r: {part: np.mean(v, axis=0).tolist() for part, v in d.items()} for r, d in got.items()}
        for r in RULES:
            n, t = out[proto_name][r]["nested"], out[proto_name][r]["test"]
            print(f"{proto_name:>7} {r:<34}{n[0]:>8.3f} / {n[1]:.3f}   | {t[0]:.3f} / {t[1]:.3f}", flush=True)
    return out


if __name__ == "__main__":
    sys.exit(main())
