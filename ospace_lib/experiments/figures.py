"""The report's figures (``reports/figures/*.png``), drawn from results and trained models."""

from __future__ import annotations

from pathlib import Path

import numpy as np

# one drawing of a frame for the report and the lessons (re-exported here for old imports)
from ..plot import draw_frame

__all__ = ["write_figures", "draw_frame"]


def _multigroup_share(path):
    import matplotlib.pyplot as plt

    from ..datasets import load_dataset, seq_split

    ds = load_dataset("CocktailParty")
    multi = np.array([len(f.conversational_groups) > 1 for f in ds], float)
    k = 16
    share = np.convolve(multi, np.ones(k) / k, mode="same")
    fig, ax = plt.subplots(figsize=(7, 3))
    ax.plot(share, label=f"share of multi-group frames ({k}-frame window)")
    sp = seq_split(len(ds))
    for name, s in sp.items():
        ax.axvline(s.start, color="k", lw=0.8, ls="--")
        ax.text(s.start + 2, 0.95, name, fontsize=8)
    ax.set_ylim(0, 1)
    ax.set_xlabel("annotated frame (time order)")
    ax.legend(loc="upper left", fontsize=8, bbox_to_anchor=(0, 0.9))
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)


def _test_frames(path, det, hms):
    import matplotlib.pyplot as plt

    from ..datasets import load_dataset, seq_split
    from ..metrics import score_frames
    from ..ospace import frame_heatmap

    ds = load_dataset("CocktailParty")
    test = range(*seq_split(len(ds))["test"].indices(len(ds)))
    dec = det.decoders["2/3"]
    scored = []
    for i in test:
        g = dec.groups(hms[i], ds[i])
        scored.append((score_frames([ds[i].groups], [g]).f1, i, g))
    scored.sort(key=lambda t: (t[0], t[1]))
    picks = [scored[-1], scored[-2], scored[0], scored[1]]
    fig, axes = plt.subplots(2, 4, figsize=(12, 6.5))
    for col, (f1, i, g) in enumerate(picks):
        kind = "good" if col < 2 else "bad"
        draw_frame(axes[0, col], ds[i], None, det.grid, frame_heatmap(ds[i], det.grid, det.D), f"frame {i}: truth",
                   cmap="magma")
        draw_frame(axes[1, col], ds[i], g, det.grid, hms[i], f"frame {i}: predicted ({kind}, F1 {f1:.2f})",
                   cmap="magma")
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)


def _folds(path, results):
    import matplotlib.pyplot as plt

    from ..reference import DANTE_FOLDS
    from ..results import Results

    r = Results(results["experiments"])
    ex = r.experiments

    def f1(name, k, T):
        # the NAME / NAME-T1 rule is Results.f1's
        try:
            return r.f1(name, T, split=f"cv5-fold{k}", part="test")
        except KeyError:
            return None

    series = [("paper model", "paper-unweighted"), ("GCFF", "gcff"), ("DANTE (ours)", "dante")]
    series += [(n, n) for n in sorted({e["name"] for e in ex if e["name"].startswith("beyond-")
                                       and not e["name"].endswith("-T1")})]
    series = [s for s in series if f1(s[1], 1, "T=2/3") is not None and f1(s[1], 1, "T=1") is not None]
    if not series:
        return
    # DANTE's authors' saved results (DS_utils file, their protocol): quoted, not run here
    series.append(("DANTE (authors' saved results)", None))
    fig, axes = plt.subplots(1, 2, figsize=(10, 3.2), sharey=True)
    w = 0.8 / len(series)
    for ax, T in zip(axes, ("T=2/3", "T=1")):
        for j, (label, name) in enumerate(series):
            if name is None:
                vals = [f[0 if T == "T=2/3" else 1] for f in DANTE_FOLDS]
            else:
                vals = [f1(name, k, T) for k in range(1, 6)]
            ax.bar(np.arange(1, 6) + (j - (len(series) - 1) / 2) * w, vals, w, label=label)
        ax.set_title(f"test F1 per fold, {T}")
        ax.set_xlabel("fold")
        ax.set_ylim(0, 1)
    axes[0].legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)


def write_figures(results: dict, models: dict, folder: Path) -> list:
    """Write the figures that the available results allow; returns their paths."""
    import matplotlib

    matplotlib.use("Agg")
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    out = [folder / "multigroup_share.png"]
    _multigroup_share(out[0])
    if "seq80" in models:
        out.append(folder / "test_frames.png")
        _test_frames(out[-1], *models["seq80"])
    out.append(folder / "fold_f1.png")
    _folds(out[-1], results)
    return [p for p in out if p.exists()]
