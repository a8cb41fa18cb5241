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
    """Test F1 of each fold, one row of panels a protocol and file: ours on the GCFF
    ``.mat`` (every detector run on it), and DANTE's on the DS_utils file beside its authors'
    saved results (quoted, not run here). The two files' orientations differ, so bars are
    compared within a row only. A row with fewer than two detectors (a run without the
    DS_utils folds, say) is left out. Returns ``{row title: the labels of its bars}``, or
    None (nothing written) when no row is left."""
    import matplotlib.pyplot as plt

    from .dante import fold_rows

    rows = fold_rows(results)
    panels = [("our protocol, GCFF .mat file", ("ours", "—"), "GCFF .mat"),
              ("DANTE's protocol, DS_utils file", ("DANTE's", "—"), "DS_utils")]
    series = [[(label, per_fold) for label, protocol, file, per_fold in rows if protocol in prot and file == fl]
              for _, prot, fl in panels]
    panels, series = [p for p, s in zip(panels, series) if len(s) > 1], [s for s in series if len(s) > 1]
    if not series:
        return None
    labels = list(dict.fromkeys(label for s in series for label, _ in s))
    colour = {label: f"C{i}" for i, label in enumerate(labels)}
    fig, axes = plt.subplots(len(series), 2, figsize=(12, 2.8 * len(series)), sharey=True, squeeze=False)
    for (title, _, _), bars, ax_row in zip(panels, series, axes):
        w = 0.8 / len(bars)
        for t, (ax, T) in enumerate(zip(ax_row, ("T=2/3", "T=1"))):
            for j, (label, per_fold) in enumerate(bars):
                ax.bar(np.arange(1, 6) + (j - (len(bars) - 1) / 2) * w, [f[t] for f in per_fold], w,
                       label=label, color=colour[label])
            ax.set_title(f"{title}: test F1, {T}", fontsize=10)
            ax.set_xlabel("fold")
            ax.set_ylim(0, 1)
    handles = {h.get_label(): h for ax in axes[:, 0] for h in ax.get_legend_handles_labels()[0]}
    fig.legend([handles[label] for label in labels], labels, loc="center left", bbox_to_anchor=(0.8, 0.5),
               fontsize=8, frameon=False)
    fig.tight_layout(rect=(0, 0, 0.8, 1))
    fig.savefig(path, dpi=100)
    plt.close(fig)
    return {title: [label for label, _ in bars] for (title, _, _), bars in zip(panels, series)}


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
