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


def f1s(frames, groups) -> list:
    """``[F1 at T=2/3, F1 at T=1]`` of ``groups`` (each frame's) against the frames' truth."""
    from ospace_lib.metrics import score_both

    s = score_both([f.groups for f in frames], groups)
    return [s["T=2/3"].f1, s["T=1"].f1]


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


def fold_blocks(cp, split: str, val: list) -> tuple:
    """Fold ``split``'s Cocktail Party validation block and test block (lists of frames of
    ``cp``), and the other datasets' validation frames: ``val`` without the block."""
    from ospace_lib.experiments.splits import part_frames, split_parts

    sp = split_parts(len(cp), split)
    block, test = part_frames(cp, sp["val"]), part_frames(cp, sp["test"])
    return block, test, [f for f in val if not any(f is g for g in block)]


def block_halves(n: int) -> list:
    """The two ways to split ``n`` frames in time order into alternate runs of 8:
    ``[(a, b), (b, a)]``, index lists, the cut chosen on the first and scored on the second."""
    import numpy as np

    half = (np.arange(n) // 8) % 2
    a, b = [i for i in range(n) if half[i] == 0], [i for i in range(n) if half[i] == 1]
    return [(a, b), (b, a)]


def fold_scores(ds, protocol: str, fit, cache=None) -> dict:
    """Each detector ``fit(split)`` returns (``{label: AffinityDetector}``) for each of the
    five folds of ``protocol`` (``cv5`` or ``cv5-dante``) over ``ds``, scored on the fold's
    Cocktail Party validation frames and on its test block at the detector's own cuts:
    ``{label: {"validation": mean, "test": mean, "test_folds": [...]}}``, each score as
    :func:`cut_scores` gives it (the means over the five folds)."""
    import numpy as np

    from ospace_lib.experiments.splits import part_frames, split_parts

    rows = {}
    for k in range(1, 6):
        split = f"{protocol}-fold{k}"
        p = split_parts(len(ds), split)
        val, test = part_frames(ds, p["val"]), list(ds.frames[p["test"]])
        for label, det in fit(split).items():
            cut = (det.thresholds_["2/3"], det.thresholds_["1"])
            rows.setdefault(label, []).append((cut_scores(val, det.frame_probabilities(val, cache), *cut),
                                               cut_scores(test, det.frame_probabilities(test, cache), *cut)))
    return {label: {"validation": np.mean([a for a, _ in r], axis=0).tolist(),
                    "test": np.mean([b for _, b in r], axis=0).tolist(), "test_folds": [b for _, b in r]}
            for label, r in rows.items()}


# ------------------------------------------------------------------ leave one dataset out

def best_cuts(validation: list, probabilities: list, mean_of_sets: bool = False) -> dict:
    """Each T's cut ``{T: cut}`` with the best validation F1 (ties to the cut nearest 0.5).

    ``validation`` and ``probabilities``: lists of frame lists and of their pair
    probabilities, one a source (dataset). Scored on their frames pooled, or with
    ``mean_of_sets`` as the mean of each source's F1."""
    from ospace_lib.beyond.adapt import _pick, sweep_cuts
    from ospace_lib.beyond.affinity import THRESHOLDS
    from ospace_lib.metrics import score_both

    sets = list(zip(validation, probabilities))
    if not mean_of_sets:
        sets = [(sum(validation, []), sum(probabilities, []))]
    table = {float(t): {"2/3": 0.0, "1": 0.0} for t in THRESHOLDS}
    for frames, probs in sets:
        for t, groups in sweep_cuts(frames, probs, THRESHOLDS).items():
            s = score_both([f.groups for f in frames], groups)
            for T in table[t]:
                table[t][T] += s[f"T={T}"].f1 / len(sets)
    return {T: _pick(table, T, 0.5) for T in ("2/3", "1")}   # AffinityDetector.tune's ties


def lodo_scores(data: dict, fit) -> dict:
    """Leave-one-dataset-out zero-shot F1 ``{dataset: [T=2/3, T=1]}`` of the rooms left out.

    ``fit(kept)`` trains on the datasets named in ``kept`` and returns a list of models,
    each ``(probabilities, cuts)``: a function from frames to their pair probabilities and
    ``{T: cut}``. With several models the F1 is their mean."""
    import numpy as np

    from ospace_lib.beyond.adapt import sweep_cuts
    from ospace_lib.experiments import beyond as B
    from ospace_lib.metrics import score_both

    f1 = {}
    for names in B.LODO.values():
        for probabilities, cuts in fit([n for n in B.ALL_DATASETS if n not in names]):
            for n in names:
                frames = list(data[n].frames)
                g = sweep_cuts(frames, probabilities(frames), sorted(set(cuts.values())))
                f1.setdefault(n, []).append([score_both([f.groups for f in frames], g[cuts[T]])[f"T={T}"].f1
                                             for T in ("2/3", "1")])
    return {n: np.mean(v, axis=0).tolist() for n, v in f1.items()}


def lodo_detectors(data: dict, cache=None, scene_orientation_noise: float | None = None, seed: int = 0,
                   scenes: list | None = None) -> dict:
    """The detectors of the new-room protocol, ``{dataset: AffinityDetector}``: for each
    room of :data:`~ospace_lib.experiments.beyond.LODO`, the put-forward recipe trained
    without it (Coffee Break's two sequences share one). ``scene_orientation_noise``
    (radians): the synthetic scenes drawn with that orientation noise instead of the
    committed configuration's; ``scenes``: these synthetic frames instead (not both)."""
    from ospace_lib.beyond.affinity import AffinityDetector
    from ospace_lib.experiments import beyond as B

    if scenes is None:
        config = None
        if scene_orientation_noise is not None:
            from ospace_lib.beyond.scenes import SceneConfig

            config = SceneConfig(orientation_noise=scene_orientation_noise)
        scenes = B._scenes(B.SYNTHETIC_SCENES, config)
    elif scene_orientation_noise is not None:
        raise ValueError("give scenes or scene_orientation_noise, not both")
    out = {}
    for names in B.LODO.values():
        tr, va = B._pooled(data, [n for n in B.ALL_DATASETS if n not in names])
        det = AffinityDetector(seed=seed).fit(tr + scenes, va, cache=cache)
        out.update({n: det for n in names})
    return out
