"""Drawing frames: people coloured by group with orientation arrows, over a heatmap or a room map.

Every lesson and the report's figures draw with these functions, so a frame looks the
same everywhere:

* people are dots with an arrow along their yaw, coloured by group (``tab10`` in the
  order the groups are given), people alone in grey;
* o-space centres are white stars, o-space candidates of a decoder cyan stars,
  transactional points / proposals crosses in their owner's colour;
* heatmaps are drawn with row 0 at the smallest y (``origin="lower"``) on their grid's
  extent; a room map (an (H, W, 3) image of the same extent) can go underneath.

:func:`scene_state` and :func:`draw_scene` are the explorer's callback (lesson 07): the
proposals, the model's heatmap and candidates, and the groups of the model and of GCFF for
one arrangement of people, as plain data, then drawn. They run without a widget, so they are
tested like any other function.

:func:`draw_track_timeline` draws :class:`~ospace_lib.tracking.GroupTracker` output over
time: one row per person, a bar wherever the person is in a group, coloured and labelled
by the group's id.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

__all__ = ["GREY", "group_colours", "draw_room", "draw_heatmap", "draw_frame", "draw_people",
           "SceneState", "scene_state", "draw_scene", "explorer", "draw_track_timeline"]

#: The colour of people alone (RGBA).
GREY = (0.6, 0.6, 0.6, 1.0)


def group_colours(ids, groups) -> list:
    """One RGBA colour per person id: the ``tab10`` colour of their group of two or more
    (in the order of ``groups``), :data:`GREY` for people alone or in no group."""
    import matplotlib.pyplot as plt

    cmap = plt.get_cmap("tab10")
    colour = {}
    for k, g in enumerate([g for g in groups if len(g) >= 2]):
        for m in g:
            colour[int(m)] = tuple(cmap(k % 10))
    return [colour.get(int(i), GREY) for i in np.asarray(ids).tolist()]


def draw_room(ax, extent, **kw):
    """The room's extent as a dashed rectangle."""
    import matplotlib.pyplot as plt

    x0, y0, x1, y1 = extent
    style = dict(fill=False, ls="--", color="k", lw=1.0)
    style.update(kw)
    return ax.add_patch(plt.Rectangle((x0, y0), x1 - x0, y1 - y0, **style))


def draw_heatmap(ax, hm, grid, cmap="viridis", alpha=1.0, floor=None, vmax=1.0):
    """A (ny, nx) heatmap on ``grid`` (row 0 at the smallest y). Cells below ``floor`` are
    left transparent, so that what is underneath (a room map) shows through."""
    hm = np.asarray(hm, dtype=float)
    if hm.shape != grid.shape:
        raise ValueError(f"heatmap shape {hm.shape} does not match the grid {grid.shape}")
    if floor is not None:
        hm = np.ma.masked_less(hm, floor)
    return ax.imshow(hm, origin="lower", extent=grid.plot_extent(), cmap=cmap, vmin=0, vmax=vmax, alpha=alpha)


def draw_people(ax, xy, yaw, colours, arrow=0.5, size=40, zorder=3):
    """Dots with an arrow ``arrow`` metres long along each yaw."""
    xy = np.asarray(xy, dtype=float).reshape(-1, 2)
    yaw = np.asarray(yaw, dtype=float).reshape(-1)
    if len(xy) == 0:
        return
    ax.scatter(xy[:, 0], xy[:, 1], c=colours, s=size, zorder=zorder, edgecolors="w", linewidths=0.8)
    ax.quiver(xy[:, 0], xy[:, 1], np.cos(yaw), np.sin(yaw), color=colours, angles="xy",
              scale_units="xy", scale=1.0 / arrow, width=0.007, zorder=zorder)


def draw_frame(ax, frame, groups=None, grid=None, hm=None, title="", *, extent=None, room_image=None,
               colours=None, proposals=None, centres=None, candidates=None, labels=False,
               cmap="viridis", hm_alpha=1.0, hm_floor=None, arrow=0.5, margin=0.0):
    """One frame: people coloured by ``groups`` (default: the frame's true groups).

    Parameters
    ----------
    frame : Frame
    groups : list of tuples of ids, optional
        The groups that colour the people (singletons and people in no group are grey).
    grid, hm : Grid and (ny, nx) array, optional
        A heatmap underneath (``cmap``, ``hm_alpha``; cells below ``hm_floor`` transparent).
    title : str
    extent : (x0, y0, x1, y1), optional
        The room: drawn as a dashed rectangle, and the axes' limits (widened by ``margin``
        and to show everyone). Without it the limits are the grid's.
    room_image : (H, W, 3) array, optional
        An overhead room map of ``extent`` (lesson 02), drawn first.
    colours : list, optional
        One colour per person instead of the group colours.
    proposals : float or (P, 2) array, optional
        Crosses at each person's proposal: a stride in metres (``xy + s (cos, sin)``) or the points.
    centres, candidates : (K, 2) arrays, optional
        O-space centres (white stars) and a decoder's candidates (cyan stars).
    labels : bool
        Write each person's id beside them.
    """
    groups = frame.groups if groups is None else groups
    colours = group_colours(frame.ids, groups) if colours is None else list(colours)
    if room_image is not None:
        if extent is None:
            raise ValueError("a room_image needs the extent it covers")
        x0, y0, x1, y1 = extent
        ax.imshow(room_image, origin="lower", extent=(x0, x1, y0, y1))
    if hm is not None:
        if grid is None:
            raise ValueError("a heatmap needs its grid")
        draw_heatmap(ax, hm, grid, cmap=cmap, alpha=hm_alpha, floor=hm_floor)
    if extent is not None:
        draw_room(ax, extent)
    if proposals is not None and frame.n_people:
        p = np.asarray(proposals, dtype=float)
        if p.ndim == 0:
            p = frame.xy + float(p) * np.stack([np.cos(frame.yaw), np.sin(frame.yaw)], axis=-1)
        p = p.reshape(-1, 2)
        for a, b, c in zip(frame.xy, p, colours):
            ax.plot([a[0], b[0]], [a[1], b[1]], color=c, lw=0.8, ls=":", zorder=2)
        ax.scatter(p[:, 0], p[:, 1], c=colours, marker="x", s=30, zorder=3)
    draw_people(ax, frame.xy, frame.yaw, colours, arrow=arrow)
    for pts, face in ((centres, "w"), (candidates, "c")):
        if pts is not None and len(pts):
            pts = np.asarray(pts, dtype=float).reshape(-1, 2)
            ax.scatter(pts[:, 0], pts[:, 1], marker="*", s=180, c=face, edgecolors="k", zorder=4)
    if labels:
        for i, p in zip(frame.ids.tolist(), frame.xy):
            ax.annotate(str(i), p, textcoords="offset points", xytext=(6, -12), fontsize=8)
    if extent is not None:
        x0, y0, x1, y1 = extent
        lo, hi = np.array([x0, y0], float), np.array([x1, y1], float)
        if frame.n_people:
            lo = np.minimum(lo, frame.xy.min(axis=0) - 0.3)
            hi = np.maximum(hi, frame.xy.max(axis=0) + 0.3)
        ax.set_xlim(lo[0] - margin, hi[0] + margin)
        ax.set_ylim(lo[1] - margin, hi[1] + margin)
    elif grid is not None:
        l, r, b, t = grid.plot_extent()
        ax.set_xlim(l, r)
        ax.set_ylim(b, t)
    ax.set_aspect("equal")
    if title:
        ax.set_title(title, fontsize=9)
    return ax


# ---------------------------------------------------------------------------- the explorer

@dataclass
class SceneState:
    """What the explorer shows for one arrangement of people.

    Attributes
    ----------
    frame : Frame
        The people (ids 0..P-1), positions and orientations as given.
    proposals : (P, 2)
        Each person's o-space proposal, ``stride`` metres in front of them.
    heatmap : (ny, nx)
        The model's heatmap on ``grid``.
    candidates : (K, 2)
        The o-space candidates its decoder keeps (peaks, merged).
    model_groups, gcff_groups : list of tuples of ids
        The groups (two or more) of the model and of GCFF.
    """

    frame: object
    grid: object
    stride: float
    proposals: np.ndarray
    heatmap: np.ndarray
    candidates: np.ndarray
    model_groups: list
    gcff_groups: list
    extent: tuple = field(default=None)


def scene_state(xy, yaw, model, gcff, extent=None) -> SceneState:
    """Run the model (a heatmap :class:`~ospace_lib.detector.GroupDetector`) and GCFF on one
    arrangement of people: positions ``xy`` (P, 2) in metres, orientations ``yaw`` (P,)
    in radians. The explorer's callback, without the widget."""
    from .datasets import Frame

    xy = np.asarray(xy, dtype=float).reshape(-1, 2)
    yaw = np.asarray(yaw, dtype=float).reshape(-1)
    frame = Frame(timestamp="explorer", ids=np.arange(len(xy)), xy=xy, yaw=yaw)
    d = model.predict(xy, yaw)
    hm = np.asarray(d.extras["heatmap"], dtype=float)
    cand, _ = model.decoder.candidates(hm)
    model_groups = [tuple(int(i) for i in g) for g in d.groups if len(g) >= 2]
    gcff_groups = [tuple(int(i) for i in g) for g in gcff.predict(xy, yaw).groups if len(g) >= 2]
    stride = float(model.stride)
    prop = xy + stride * np.stack([np.cos(yaw), np.sin(yaw)], axis=-1)
    return SceneState(frame=frame, grid=model.grid, stride=stride, proposals=prop, heatmap=hm,
                      candidates=np.asarray(cand, float).reshape(-1, 2), model_groups=model_groups,
                      gcff_groups=gcff_groups, extent=tuple(extent) if extent is not None else model.grid.extent)


def draw_scene(axes, state: SceneState):
    """The explorer's picture on two axes: the model's heatmap, candidates (cyan stars),
    proposals (crosses) and groups on the left; GCFF's groups on the right."""
    left, right = axes
    for ax in axes:
        ax.cla()
    draw_frame(left, state.frame, state.model_groups, state.grid, state.heatmap, extent=state.extent,
               proposals=state.proposals, candidates=state.candidates, labels=True,
               title=f"model: {state.model_groups or 'no group'}")
    draw_frame(right, state.frame, state.gcff_groups, extent=state.extent, proposals=state.proposals,
               labels=True, title=f"GCFF: {state.gcff_groups or 'no group'}")
    return axes


def explorer(frames, model, gcff, extent=None, figsize=(10, 4.6)):  # pragma: no cover - needs a browser
    """An ipywidgets explorer over ``frames`` (a Dataset or a list of Frames): a slider steps
    through the frames, and each person's x, y (metres) and yaw (degrees) have sliders of
    their own. Every change recomputes :func:`scene_state` and redraws :func:`draw_scene`.
    Returns the widget; the work is done by those two functions, which the tests call."""
    import ipywidgets as w
    import matplotlib.pyplot as plt

    frames = list(frames)
    extent = tuple(extent) if extent is not None else tuple(model.grid.extent)
    x0, y0, x1, y1 = extent
    out = w.Output()
    pick = w.IntSlider(value=0, min=0, max=len(frames) - 1, description="frame", continuous_update=False)
    people = w.VBox()
    sliders = []
    class Explorer(w.VBox):
        def __repr__(self):  # what a page without a kernel (the course site) shows instead of the sliders
            return "Explorer: sliders for the frame and each person's x, y, yaw (live in JupyterLab only)"

    box = Explorer([pick, people, out])

    def redraw(_=None):
        xy = [[sx.value, sy.value] for sx, sy, _ in sliders]
        yaw = [np.radians(sa.value) for _, _, sa in sliders]
        state = scene_state(xy, yaw, model, gcff, extent)
        with out:
            out.clear_output(wait=True)
            fig, axes = plt.subplots(1, 2, figsize=figsize)
            draw_scene(axes, state)
            fig.tight_layout()
            plt.show()

    def load_frame(_=None):
        f = frames[pick.value]
        sliders.clear()
        rows = []
        for k in range(f.n_people):
            opts = dict(step=0.05, continuous_update=False, readout_format=".2f")
            sx = w.FloatSlider(value=float(np.clip(f.xy[k, 0], x0, x1)), min=x0, max=x1, description=f"{k} x", **opts)
            sy = w.FloatSlider(value=float(np.clip(f.xy[k, 1], y0, y1)), min=y0, max=y1, description="y", **opts)
            sa = w.IntSlider(value=int(round(np.degrees(f.yaw[k]))), min=-180, max=180, step=5, description="yaw°",
                             continuous_update=False)
            for s in (sx, sy, sa):
                s.observe(redraw, names="value")
            sliders.append((sx, sy, sa))
            rows.append(w.HBox([sx, sy, sa]))
        people.children = rows
        redraw()

    pick.observe(load_frame, names="value")
    load_frame()
    return box


def draw_track_timeline(ax, tracked, times=None, min_run: int = 1, label_every: float = 0.0):
    """A timeline of tracked groups: person ids up the y axis, time along x.

    Parameters
    ----------
    ax : matplotlib Axes
    tracked : sequence of :class:`~ospace_lib.tracking.TrackedFrame`
        In time order.
    times : sequence of float, optional
        Each frame's time (seconds, say); default the frame index.
    min_run : int, default 1
        Bars shorter than this many frames are not labelled.
    label_every : float, default 0
        Label a bar with its group id at its start (and again every ``label_every`` time
        units along it when > 0).

    Returns
    -------
    dict
        ``{group id: colour}`` of the ids drawn (the same id, the same colour).
    """
    import matplotlib.pyplot as plt

    times = np.arange(len(tracked), dtype=float) if times is None else np.asarray(times, dtype=float)
    step = float(np.median(np.diff(times))) if len(times) > 1 else 1.0
    runs = {}  # (person, group id) -> list of [start index, end index]
    for t, fr in enumerate(tracked):
        for g in fr.groups:
            for p in g.members:
                r = runs.setdefault((p, g.id), [])
                if r and r[-1][1] == t - 1:
                    r[-1][1] = t
                else:
                    r.append([t, t])
    people = sorted({p for p, _ in runs})
    row = {p: k for k, p in enumerate(people)}
    cmap = plt.get_cmap("tab20")
    colour = {gid: cmap(k % 20) for k, gid in enumerate(sorted({gid for _, gid in runs}))}
    for (p, gid), rs in sorted(runs.items()):
        for a, b in rs:
            x0, x1 = times[a], times[b] + step
            ax.barh(row[p], x1 - x0, left=x0, height=0.7, color=colour[gid], linewidth=0)
            if b - a + 1 >= min_run:
                marks = [x0] if label_every <= 0 else np.arange(x0, x1 - 0.5 * label_every, label_every)
                for x in marks:
                    ax.text(x + 0.2 * step, row[p], str(gid), fontsize=7, va="center", ha="left")
    ax.set_yticks(range(len(people)))
    ax.set_yticklabels([str(p) for p in people], fontsize=7)
    ax.set_ylabel("person")
    ax.set_xlim(times[0], times[-1] + step if len(times) else 1)
    return colour
