"""Variants of the pair model's training, chosen by the leave-one-dataset-out mean.

For each variant of the training set (the put-forward recipe: every dataset's seq80
training frames, plus synthetic scenes; the variants change the scenes and add noisy
copies of the training frames), the model is trained once per room left out (Coffee
Break's two sequences together) and scored zero-shot on every frame of the room left
out: the mean over the four datasets is the selection criterion (no test frame chooses
anything). Reported beside it, not used to choose: the model trained on all four
datasets, on Cocktail Party's paper test frames, clean and perturbed as a worse tracker
would see them (0.2 m and 30 degrees, 5 seeded draws; :mod:`ospace_lib.experiments.robustness`).

    python benchmarks/newroom_variants.py [--variants scenes0,scenes200,...] [--json out.json]

Variants: ``scenesN`` (N synthetic scenes, seed 1), ``scenesN+noisy`` (also one copy of
every real training frame with 0.1 m / 15 degree noise, seed 2), ``scenesN+noisy2``
(0.2 m / 30 degrees), ``scenesN+headsS`` (the scenes drawn with an orientation noise of S
radians instead of the committed 0.35; ``scene_variants.py`` varies the scenes further).
About a minute a variant on the 2-core CPU.
"""

import argparse
import json
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))


def training(data, names, variant):
    import numpy as np

    from ospace_lib.beyond.scenes import SceneConfig, perturb_frame
    from ospace_lib.experiments import beyond as B

    n = int(variant.split("+")[0].removeprefix("scenes"))
    heads = [v for v in variant.split("+") if v.startswith("heads")]
    # headsS: the scenes drawn with another orientation noise (radians)
    config = SceneConfig(orientation_noise=float(heads[0].removeprefix("heads"))) if heads else None
    tr, va = B._pair_training(data, names, scenes=n, scene_config=config)
    if "+noisy" in variant:
        sigma, deg = (0.2, 30) if variant.endswith("noisy2") else (0.1, 15)
        rng = np.random.default_rng(2)
        real = B._pooled(data, names)[0]     # the datasets' training frames, without the scenes
        tr = tr + [perturb_frame(f, rng, sigma, np.radians(deg)) for f in real]
    return tr, va


def main():
    import numpy as np

    from ospace_lib.beyond.affinity import AffinityDetector, FeatureCache
    from ospace_lib.datasets import load_dataset
    from ospace_lib.experiments import beyond as B
    from ospace_lib.experiments.robustness import perturbed_sets
    from ospace_lib.experiments.splits import split_parts
    from ospace_lib.metrics import score_both

    ap = argparse.ArgumentParser()
    ap.add_argument("--variants", default="scenes0,scenes100,scenes200,scenes400,scenes200+noisy,scenes200+noisy2")
    ap.add_argument("--json", default=None)
    args = ap.parse_args()
    data = {n: load_dataset(n) for n in B.ALL_DATASETS}
    cp = data["CocktailParty"]
    test = list(cp.frames[split_parts(len(cp), "seq80")["test"]])
    every = perturbed_sets(test, draws=5, seed=0)     # the report's draws (seeded by condition index)
    clean_noisy = {c: every[c] for c in ((0.0, 0, 0.0), (0.2, 30, 0.0))}
    cache = FeatureCache()
    rows = []
    print(f"{'variant':<20}{'LODO zero-shot mean':>22}{'test clean':>16}{'test 0.2 m / 30°':>20}{'s':>6}")
    for variant in args.variants.split(","):
        t = time.time()
        f1 = []
        for left, names in B.LODO.items():
            kept = [n for n in B.ALL_DATASETS if n not in names]
            det = AffinityDetector(seed=0).fit(*training(data, kept, variant), cache=cache)
            for n in names:
                ds = data[n]
                probs = det.frame_probabilities(ds.frames, cache)
                f1.append([score_both([f.groups for f in ds.frames],
                                      det.predict_frames(ds.frames, T=T, probabilities=probs))[f"T={T}"].f1
                           for T in ("2/3", "1")])
        lodo = np.mean(f1, axis=0)
        det = AffinityDetector(seed=0).fit(*training(data, B.ALL_DATASETS, variant), cache=cache)
        rob = {}
        for cond, draws in clean_noisy.items():
            rob[cond] = np.mean([[score_both([f.groups for f in fr], det.predict_frames(fr, T=T))[f"T={T}"].f1
                                  for T in ("2/3", "1")] for fr in draws], axis=0)
        clean, noisy = rob[(0.0, 0, 0.0)], rob[(0.2, 30, 0.0)]
        rows.append({"variant": variant, "lodo_zero_shot": lodo.tolist(), "per_dataset": f1,
                     "test_clean": clean.tolist(), "test_noisy": noisy.tolist(), "seconds": time.time() - t})
        print(f"{variant:<20}{lodo[0]:>13.3f} / {lodo[1]:.3f}{clean[0]:>9.3f} / {clean[1]:.3f}"
              f"{noisy[0]:>13.3f} / {noisy[1]:.3f}{time.time() - t:>6.0f}", flush=True)
    best = max(rows, key=lambda r: sum(r["lodo_zero_shot"]))
    print(f"best by the LODO mean (both T summed): {best['variant']}")
    if args.json:
        Path(args.json).write_text(json.dumps(rows, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
