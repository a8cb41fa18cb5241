"""Training on Cocktail Party's tracked frames, labelled by the nearest annotated frame.

Cocktail Party's ``.mat`` holds 25,052 tracked frames at 15 Hz; every 75th (5 s) is
annotated. Groups change far more slowly than the tracker's positions and orientations,
so the tracked frames a second or two around an annotated *training* frame are the same
groups seen through fresh tracker noise: real noise, not the Gaussian jitter that did
not help. This trains the put-forward pair detector (every dataset's training frames,
the synthetic scenes, the cut tuned on the pooled validation frames) with, for each
Cocktail Party training frame, copies read from the tracked frames ``--offsets`` apart
(in tracked frames, both sides), each carrying the annotated frame's groups. A copy is
made only where the tracked frame has exactly the annotated frame's people. The model
still predicts from one frame at a time: nothing of the tracks is read at prediction.

Rows, on the same folds (``--protocols``: ``cv5`` ours, ``cv5-dante`` DANTE's, both on the
``.mat``), means of five folds, F1 T=2/3 / T=1:

* the put-forward recipe;
* the same with every Cocktail Party training frame repeated as often as it gets copies
  (a control: the copies' weight without their new views);
* the tracked copies, one row per offset set.

Each on the fold's Cocktail Party validation frames (the cut tuned on the pooled
validation frames, as ``reproduce`` tunes it) and on its test block, each T on its own
cut, and both T on the T=1 cut (one detection, as DANTE's authors score). Validation
chooses; the test columns are reported, not used.

    python benchmarks/dense_labels.py [--protocols cv5,cv5-dante] [--offsets 15;8,15,23,30] [--json out.json]

Not a test: a few minutes on the 2-core CPU.
"""

import argparse
import json
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))


def tracked_copies(dense, annotated_index, train_frames, offsets):
    """For each annotated training frame, the tracked frames ``offsets`` away (both sides)
    that hold exactly its people, given its groups. ``annotated_index``: each annotated
    frame's position among the tracked frames, by timestamp."""
    out = []
    for f in train_frames:
        at = annotated_index[f.timestamp]
        for o in offsets:
            for k in (at - o, at + o):
                if not 0 <= k < len(dense):
                    continue
                g = dense[k]
                if g.annotated or set(g.ids.tolist()) != set(f.ids.tolist()):
                    continue
                out.append(g.replace(groups=f.groups, timestamp=f"{f.timestamp}{k - at:+d}"))
    return out


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--protocols", default="cv5,cv5-dante")
    ap.add_argument("--offsets", default="15;8,15,23,30", help="offset sets, ';' between sets")
    ap.add_argument("--json", default=None)
    args = ap.parse_args()

    from _folds import fold_data, fold_scores

    from ospace_lib.beyond.affinity import AffinityDetector, FeatureCache
    from ospace_lib.datasets import load_dataset
    from ospace_lib.experiments import beyond as B

    data, ds, _ = fold_data("CocktailParty")
    dense = load_dataset("CocktailParty", annotated_only=False).frames
    annotated_index = {f.timestamp: k for k, f in enumerate(dense) if f.annotated}
    offset_sets = [tuple(int(x) for x in s.split(",")) for s in args.offsets.split(";")]
    cache = FeatureCache()

    out = {}
    for proto in args.protocols.split(","):
        def fit(split):
            tr, va = B._pair_training(data, cp_split=split)
            cp_train = B._parts(ds, split)[0]
            variants = {"put forward": tr}
            for offs in offset_sets:
                copies = tracked_copies(dense, annotated_index, cp_train, offs)
                reps = 2 * len(offs)   # copies each frame can get (fewer where people enter or leave)
                variants.setdefault(f"control: Cocktail Party training frames x{reps + 1}", tr + cp_train * reps)
                variants[f"tracked copies at +-{','.join(map(str, offs))}"] = tr + copies
            print(f"{split}: " + ", ".join(f"{len(v)} training frames" for v in variants.values()),
                  file=sys.stderr, flush=True)
            return {label: AffinityDetector().fit(frames, va, cache=cache) for label, frames in variants.items()}

        rows = fold_scores(ds, proto, fit, cache)
        print(f"\n.mat, protocol {proto}; mean of five folds, F1 T=2/3 / T=1 (each T on its own cut | "
              "one detection)\n")
        print("| training | validation | validation, one detection | test | test, one detection |")
        print("|---|---|---|---|---|")
        fmt = lambda m: f"{m[0]:.3f} / {m[1]:.3f} | {m[2]:.3f} / {m[1]:.3f}"  # noqa: E731
        out[proto] = rows
        for label, r in rows.items():
            print(f"| {label} | {fmt(r['validation'])} | {fmt(r['test'])} |", flush=True)
    if args.json:
        Path(args.json).write_text(json.dumps(out, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
