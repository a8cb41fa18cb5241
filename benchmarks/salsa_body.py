"""Train on SALSA's body orientations instead of its head orientations?

An f-formation is held by the lower body: Kendon's o-space is where the members'
transactional segments, which follow the hips and feet, overlap, while heads turn to
whoever speaks. SALSA's file holds both orientations for every person; the put-forward
pair model reads the head (``load_dataset``'s default), as Cocktail Party's and Coffee
Break's files give only one. This script trains the put-forward recipe with SALSA's
training and validation frames read with ``angle="body"`` instead, everything else
unchanged, and scores it where SALSA is not scored, so the comparison is about what the
other rooms learn from it:

* Cocktail Party's five sequential folds, validation (chooses) and test (reported), each
  T on its own cut and both on the T=1 cut (one detection), under ``--protocols`` and on
  ``--files`` (the GCFF ``.mat`` and DANTE's DS_utils file);
A third row reads each SALSA person halfway between head and body (their circular
mean). Rows:

* the leave-one-dataset-out zero-shot F1 of Cocktail Party and Coffee Break (SALSA in
  training), with SALSA's own zero-shot row (trained without it, scored on its head and
  on its body orientations) beside.

    python benchmarks/salsa_body.py [--files CocktailParty,dsutils/CocktailParty] [--protocols cv5,cv5-dante] [--json out.json]

Not a test: about six minutes on the 2-core CPU.

Measured on the AMD machine, F1 T=2/3 / T=1, five-fold means, validation (one detection),
test (one detection):

    .mat, ours         head (put forward)  0.879 / 0.695 (0.874)  0.830 / 0.610 (0.845)
                       body                0.867 / 0.697 (0.871)  0.856 / 0.617 (0.843)
                       between             0.869 / 0.683 (0.866)  0.852 / 0.609 (0.843)
    .mat, DANTE's      head (put forward)  0.853 / 0.656 (0.851)  0.855 / 0.603 (0.830)
                       body                0.847 / 0.645 (0.851)  0.860 / 0.637 (0.854)
                       between             0.846 / 0.639 (0.848)  0.858 / 0.641 (0.855)
    DS_utils, ours     head (put forward)  0.899 / 0.756 (0.888)  0.826 / 0.676 (0.830)
                       body                0.900 / 0.762 (0.887)  0.838 / 0.717 (0.864)
                       between             0.894 / 0.766 (0.899)  0.836 / 0.676 (0.830)
    DS_utils, DANTE's  head (put forward)  0.878 / 0.716 (0.854)  0.826 / 0.736 (0.877)
                       body                0.876 / 0.717 (0.861)  0.829 / 0.743 (0.881)
                       between             0.878 / 0.719 (0.862)  0.831 / 0.741 (0.884)

Leave one dataset out (SALSA scored on its head orientations, as the put-forward row):
head 0.805 / 0.548, body 0.808 / 0.564, between 0.807 / 0.546; Cocktail Party's T=1 moves
most (0.394, 0.469, 0.434).

No row raises validation by 0.01 at both T (lesson 10's bar) under any file and protocol,
nor the leave-one-dataset-out mean (the trees' seed alone moves it by up to 0.010 /
0.015), so SALSA's head orientations stay. The test blocks gain from the body
orientations, most at T=1 and on DANTE's file with one detection (0.881 / 0.743 against
0.877 / 0.736), but test frames choose nothing, and no row comes near 0.90 / 0.76.
"""

import argparse
import json
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))


def between(head, body):
    """SALSA with each person's orientation halfway between head and body (the circular
    mean of the two)."""
    import dataclasses

    import numpy as np

    frames = [h.replace(yaw=np.angle(np.exp(1j * h.yaw) + np.exp(1j * b.yaw)), check_units=False)
              for h, b in zip(head.frames, body.frames)]
    return dataclasses.replace(head, frames=frames)


def main():
    from _folds import fold_data, fold_scores
    from ospace_lib.beyond.affinity import AffinityDetector, FeatureCache
    from ospace_lib.datasets import load_dataset
    from ospace_lib.experiments import beyond as B
    from ospace_lib.metrics import score_both

    ap = argparse.ArgumentParser()
    ap.add_argument("--files", default="CocktailParty,dsutils/CocktailParty")
    ap.add_argument("--protocols", default="cv5,cv5-dante")
    ap.add_argument("--no-lodo", action="store_true")
    ap.add_argument("--json", default=None)
    args = ap.parse_args()
    head, body = load_dataset("SALSA"), load_dataset("SALSA", angle="body")
    mid = between(head, body)
    cache = FeatureCache()
    fmt = lambda m: f"{m[0]:.3f} / {m[1]:.3f}, one detection {m[2]:.3f} / {m[1]:.3f}"  # noqa: E731
    out = {}
    for file in args.files.split(","):
        _, ds, data = fold_data(file)
        variants = {"SALSA head (put forward)": data, "SALSA body": dict(data, SALSA=body),
                    "SALSA between": dict(data, SALSA=mid)}
        for proto in args.protocols.split(","):
            rows = fold_scores(ds, proto, lambda split: {
                label: AffinityDetector().fit(*B._pair_training(d, cp_split=split), cache=cache)
                for label, d in variants.items()}, cache)
            print(f"\n{file}, protocol {proto}: mean of five folds, F1 T=2/3 / T=1")
            out[f"{file} {proto}"] = rows
            for label, r in rows.items():
                print(f"  {label:<26} validation {fmt(r['validation'])}   test {fmt(r['test'])}", flush=True)

    if not args.no_lodo:
        data = {n: load_dataset(n) for n in B.ALL_DATASETS}
        print("\nleave one dataset out, zero-shot, every frame, F1 T=2/3 / T=1")
        lodo = {}
        for label, d in {"SALSA head (put forward)": data, "SALSA body": dict(data, SALSA=body),
                         "SALSA between": dict(data, SALSA=mid)}.items():
            res = {}
            for names in B.LODO.values():
                kept = [n for n in B.ALL_DATASETS if n not in names]
                det = AffinityDetector(seed=0).fit(*B._pair_training(d, kept), cache=cache)
                scored = {n: d[n] for n in names}
                if names == ("SALSA",):
                    scored = {"SALSA (head)": data["SALSA"], "SALSA (body)": body}
                for n, room in scored.items():
                    frames = list(room.frames)
                    p = det.frame_probabilities(frames, cache)
                    truth = [f.groups for f in frames]
                    res[n] = [score_both(truth, det.predict_frames(frames, T=T, probabilities=p))[f"T={T}"].f1
                              for T in ("2/3", "1")]
            lodo[label] = res
            print(f"  {label:<26} " + "  ".join(f"{n} {v[0]:.3f} / {v[1]:.3f}" for n, v in res.items()), flush=True)
        out["lodo"] = lodo
    if args.json:
        Path(args.json).write_text(json.dumps(out, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
