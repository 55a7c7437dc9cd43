"""Plots of maps, obstacles and paths (the only module that imports matplotlib).

Every function takes ``ax=None`` (a new figure is made when omitted) and returns the axes, so plots
compose: ``ax = plot_map(grid); plot_paths({"astar": res.path}, ax=ax)``. Axes are world metres
with ``origin="lower"`` so that north is up (row 0 of the cost array is the south edge).
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path as FsPath
from typing import TYPE_CHECKING, Any

import numpy as np

from ..errors import InvalidParameter
from ..types import PointLike, PointsLike

if TYPE_CHECKING:
    from ..maps.grid import GridMap
    from ..path.path import Path
    from ..scenarios.loader import Scenario

__all__ = [
    "EXPANDED_COLOR",
    "FREE_COLOR",
    "LETHAL_COLOR",
    "UNKNOWN_COLOR",
    "check_image_path",
    "cost_colormap",
    "map_classes",
    "mapped_box",
    "plot_expanded",
    "plot_map",
    "plot_paths",
    "plot_scenario",
    "save_figure",
]

#: Lethal cells (walls, obstacles): solid black on every map.
LETHAL_COLOR = "#000000"
#: Unknown cells (an occupancy map's unmapped space, the ``unknown`` layer): mid grey.
UNKNOWN_COLOR = "#9a9a9a"
#: Free cells of a one-cost map, and the cheapest end of the cost colours: near white.
FREE_COLOR = "#f7f7f0"
#: Expanded cells (``--show-expanded``): magenta, translucent, one cell each.
EXPANDED_COLOR = "#e0119d"
# The cost colours above the free colour: pale green, green, ochre, rust (no black, no grey,
# so that lethal and unknown cells stand out on any cost).
_COST_COLORS = (FREE_COLOR, "#c7e9a0", "#74c476", "#d9a441", "#a0401c")


def cost_colormap() -> Any:
    """The default cost colour map: near white (cheapest) through green and ochre to rust.

    Black (lethal) and grey (unknown) are kept out of it, so that those cells read on any cost.
    """
    from matplotlib.colors import LinearSegmentedColormap

    return LinearSegmentedColormap.from_list("terrapath-cost", list(_COST_COLORS))


def map_classes(grid: GridMap, unknown: Any = None) -> tuple[np.ndarray, np.ndarray]:
    """``(lethal, unknown)`` masks of a map, shape (ny, nx).

    ``unknown`` is taken as given (a boolean mask of the cost's shape), else from the map's
    ``unknown`` layer (non-zero cells; the ROS loader sets it on the cells nav2 calls unknown),
    else no cell is unknown. A lethal cell is never unknown.

    Examples
    --------
    >>> import numpy as np, terrapath as tp
    >>> g = tp.GridMap([[1.0, np.inf, 10.0]]).with_layers(unknown=[[0.0, 0.0, 1.0]])
    >>> [m.tolist() for m in map_classes(g)]
    [[[False, True, False]], [[False, False, True]]]
    """
    lethal = np.asarray(grid.lethal)
    if unknown is None:
        layer = grid.layers.get("unknown")
        unk = np.zeros(grid.shape, dtype=bool) if layer is None else np.nan_to_num(layer) != 0
    else:
        unk = np.asarray(unknown, dtype=bool)
        if unk.shape != grid.shape:
            raise InvalidParameter(
                f"unknown: must be a mask of the map's shape {grid.shape}, got shape {unk.shape}"
            )
    return lethal, unk & ~lethal


def mapped_box(
    grid: GridMap, unknown: Any = None, *, margin: float | None = None
) -> tuple[float, float, float, float]:
    """``(xmin, xmax, ymin, ymax)`` in metres of a map's mapped area, for cropping a plot.

    The mapped area is the bounding box of the cells that are not unknown (on a map with
    unknown cells, so that the walls around the mapped space stay in), else of the cells that
    are not lethal (a Moving AI map's solid margin is left out), widened by ``margin`` metres
    (default: 3 % of the box's larger side, at least 3 cells) and clipped to the map. A map
    with no such cell gives its whole extent.

    Examples
    --------
    >>> import numpy as np, terrapath as tp
    >>> cost = np.full((100, 100), np.inf)
    >>> cost[40:60, 20:50] = 1.0
    >>> mapped_box(tp.GridMap(cost), margin=1.0)
    (19.0, 51.0, 39.0, 61.0)
    """
    lethal, unk = map_classes(grid, unknown)
    inside = ~unk if unk.any() else ~lethal
    if not inside.any():
        return grid.extent
    rows = np.flatnonzero(inside.any(axis=1))
    cols = np.flatnonzero(inside.any(axis=0))
    (x0, y0), (x1, y1) = (
        grid.cells_to_world(np.array([cols[0], cols[-1]]), np.array([rows[0], rows[-1]]))
        - grid.resolution / 2.0
    )
    x1, y1 = x1 + grid.resolution, y1 + grid.resolution
    if margin is None:
        margin = max(3.0 * grid.resolution, 0.03 * max(x1 - x0, y1 - y0))
    ex = grid.extent
    return (
        max(ex[0], float(x0) - margin),
        min(ex[1], float(x1) + margin),
        max(ex[2], float(y0) - margin),
        min(ex[3], float(y1) + margin),
    )


def _mask_image(mask: np.ndarray, color: str, alpha: float = 1.0) -> np.ndarray:
    """RGBA image: ``color`` on the mask, transparent elsewhere."""
    from matplotlib.colors import to_rgba

    img = np.zeros((*mask.shape, 4))
    img[mask] = to_rgba(color, alpha)
    return img


def widen_limits(ax: Any, xy: np.ndarray, pad: float) -> None:
    """Widen the axes' limits to hold the points ``xy`` (K, 2), ``pad`` metres around them."""
    x0, x1 = ax.get_xlim()
    y0, y1 = ax.get_ylim()
    ok = np.isfinite(xy).all(axis=1)
    if not ok.any():
        return
    lo, hi = xy[ok].min(axis=0) - pad, xy[ok].max(axis=0) + pad
    ax.set_xlim(min(x0, float(lo[0])), max(x1, float(hi[0])))
    ax.set_ylim(min(y0, float(lo[1])), max(y1, float(hi[1])))


def _legend_patch(ax: Any, color: str, label: str, alpha: float = 1.0) -> None:
    """A legend entry (an empty filled patch) for a class of cells."""
    ax.fill([], [], color=color, alpha=alpha, label=label, linewidth=0.5, edgecolor="#606060")


def pyplot() -> Any:
    """``matplotlib.pyplot``, imported on first use (the package itself never imports it)."""
    # matplotlib falls back to the Agg backend by itself when no display is available.
    import matplotlib.pyplot as plt

    return plt


def axes_or_new(ax: Any, figsize: tuple[float, float] = (7.5, 6.5)) -> Any:
    """``ax``, or the axes of a new figure of ``figsize`` inches when ``ax`` is None."""
    if ax is not None:
        return ax
    plt = pyplot()
    _, ax = plt.subplots(figsize=figsize, constrained_layout=True)
    return ax


def plot_map(
    grid: GridMap,
    ax: Any = None,
    *,
    terrain: np.ndarray | None = None,
    show_field: bool = True,
    colorbar: bool = True,
    cmap: Any = None,
    lethal_color: str = LETHAL_COLOR,
    title: str | None = None,
    relief: bool | None = None,
    unknown: Any = None,
    crop: bool | float = False,
    legend: bool = True,
) -> Any:
    """Draw a :class:`~terrapath.GridMap` as a map: lethal black, unknown grey, cost in colour.

    Cells are drawn by class: lethal cells solid black, unknown cells (an occupancy map's
    unmapped space: ``unknown``, else the map's ``unknown`` layer) mid grey, and the others by
    their cost per metre. Where the known costs vary they are coloured from near white
    (cheapest) through green and ochre to rust, with a colour bar; on a one-cost map (a ROS
    occupancy map, a Moving AI map) every free cell is near white and there is no colour bar.
    Each class present gets a legend entry ("free (cost 1)", "unknown (cost 10)", "lethal").

    A map with an ``elevation`` layer is drawn over its relief (:mod:`terrapath.viz.relief`):
    the cost colours blended with a hillshade lit from the north-west, and contour lines
    labelled every N metres (N from the relief, in the legend); the colour bar still shows
    the cost, and lethal cells stay solid.

    Parameters
    ----------
    grid : GridMap
    ax : matplotlib Axes, optional
    terrain : ndarray (ny, nx), optional
        Cost before obstacle fields; when given with ``show_field``, the obstacle fields are drawn
        as contours of ``grid.cost - terrain`` over the terrain shading.
    show_field : bool
        Draw obstacle cost-field contours (needs ``terrain``).
    colorbar : bool
        Add a colour bar labelled "cost per metre" (only where the known costs vary).
    cmap : str or Colormap, optional
        The cost colours; default :func:`cost_colormap`.
    relief : bool, optional
        Draw the hillshade and contours; default: when the map has an ``elevation`` layer.
        False draws the cost alone (as for a map without elevation).
    unknown : array_like of bool (ny, nx), optional
        The unknown cells; default: the map's ``unknown`` layer (see :func:`map_classes`).
    crop : bool or float
        Show only the mapped area (:func:`mapped_box`); a number is the margin in metres.
    legend : bool
        Draw the legend of the classes present (a later ``ax.legend()`` redraws it with the
        paths' entries too).

    Returns
    -------
    matplotlib Axes

    Examples
    --------
    >>> import numpy as np, terrapath as tp
    >>> cost = np.ones((20, 30)); cost[5:9, 5:25] = np.inf
    >>> ax = plot_map(tp.GridMap(cost))
    >>> [t.get_text() for t in ax.get_legend().get_texts()], len(ax.figure.axes)  # no colour bar
    (['free (cost 1)', 'lethal'], 1)
    >>> pyplot().close(ax.figure)
    """
    ax = axes_or_new(ax)
    cost = np.asarray(grid.cost, dtype=float)
    lethal, unk = map_classes(grid, unknown)
    known = ~lethal & ~unk
    # NaN where not a known cost (lethal or unknown cells get their own colours on top)
    shade = np.where(known, cost, np.nan)
    finite = cost[known]
    vmin, vmax = (float(finite.min()), float(finite.max())) if finite.size else (1.0, 1.0)
    varies = vmax > vmin
    if not varies:
        vmax = vmin + 1.0
    if cmap is None:
        cmap = cost_colormap()
    if not varies:  # one cost: every free cell the free colour
        from matplotlib.colors import ListedColormap

        cmap = ListedColormap([FREE_COLOR])
    if relief is None:
        relief = "elevation" in grid.layers
    elif relief and "elevation" not in grid.layers:
        raise InvalidParameter(
            "relief: True needs a map with an 'elevation' layer, got layers "
            f"{sorted(grid.layers) or 'none'}"
        )
    if relief:
        from .relief import draw_relief

        im = draw_relief(ax, grid, shade, cmap=cmap, vmin=vmin, vmax=vmax)
    else:
        im = ax.imshow(
            shade,
            origin="lower",
            extent=grid.extent,
            cmap=cmap,
            vmin=vmin,
            vmax=vmax,
            interpolation="nearest",
        )
    if not varies and finite.size:
        _legend_patch(ax, FREE_COLOR, f"free (cost {vmin:g})")
    if unk.any():
        ax.imshow(
            _mask_image(unk, UNKNOWN_COLOR),
            origin="lower",
            extent=grid.extent,
            interpolation="nearest",
        )
        ucost = np.unique(cost[unk])
        what = f"cost {ucost[0]:g}" if ucost.size == 1 else f"cost {ucost[0]:g}-{ucost[-1]:g}"
        _legend_patch(ax, UNKNOWN_COLOR, f"unknown ({what})")
    if lethal.any():
        from matplotlib.colors import ListedColormap

        # a masked scalar image (NaN off the lethal cells), the last image of the map
        ax.imshow(
            np.where(lethal, 1.0, np.nan),
            origin="lower",
            extent=grid.extent,
            cmap=ListedColormap([lethal_color]),
            vmin=0,
            vmax=1,
            interpolation="nearest",
        )
        _legend_patch(ax, lethal_color, "lethal")
    if terrain is not None and show_field:
        # obstacle fields: cost above the terrain, on cells where both are finite (a lethal
        # cell, of the terrain or of an obstacle, has no field; inf - inf is no number)
        terr = np.asarray(terrain, dtype=float)
        extra = np.zeros_like(cost)
        np.subtract(cost, terr, out=extra, where=~lethal & np.isfinite(terr))
        if extra.max() > 0:
            xs = grid.cells_to_world(np.arange(grid.nx), np.zeros(grid.nx))[:, 0]
            ys = grid.cells_to_world(np.zeros(grid.ny), np.arange(grid.ny))[:, 1]
            ax.contour(xs, ys, extra, levels=4, colors="#b03020", linewidths=0.6, alpha=0.7)
    if colorbar and varies:
        ax.figure.colorbar(im, ax=ax, label="cost per metre", shrink=0.85)
    ax.set_xlabel("x (m, east)")
    ax.set_ylabel("y (m, north)")
    ax.set_aspect("equal")
    if crop is not False:
        margin = None if crop is True else float(crop)
        x0, x1, y0, y1 = mapped_box(grid, unk, margin=margin)
        ax.set_xlim(x0, x1)
        ax.set_ylim(y0, y1)
    if title:
        ax.set_title(title)
    if legend and ax.get_legend_handles_labels()[1]:
        ax.legend(loc="best", fontsize=8, framealpha=0.85)
    ax._terrapath_map = grid  # for plot_expanded's cells
    return ax


def plot_paths(
    paths: Mapping[str, Path | PointsLike | None],
    ax: Any = None,
    *,
    start: PointLike | None = None,
    goal: PointLike | None = None,
    legend: bool = True,
    linewidth: float = 1.8,
) -> Any:
    """Overlay several paths (``{label: Path or (N, 2) array}``) with a legend.

    ``None`` values (no path) are listed in the legend as "(no path)".
    """
    ax = axes_or_new(ax)
    for label, p in paths.items():
        if p is None:
            ax.plot([], [], linestyle="none", label=f"{label} (no path)")
            continue
        xy = np.asarray(getattr(p, "xy", p), dtype=float)
        ax.plot(xy[:, 0], xy[:, 1], linewidth=linewidth, label=label)
    if start is not None:
        ax.plot(
            *np.asarray(start, dtype=float)[:2],
            marker="o",
            color="#1060d0",
            markersize=8,
            linestyle="none",
            label="start",
            markeredgecolor="white",
        )
    if goal is not None:
        ax.plot(
            *np.asarray(goal, dtype=float)[:2],
            marker="*",
            color="#d01010",
            markersize=13,
            linestyle="none",
            label="goal",
            markeredgecolor="white",
        )
    if legend:
        ax.legend(loc="best", fontsize=8, framealpha=0.85)
    return ax


def plot_expanded(
    points: PointsLike,
    ax: Any = None,
    *,
    grid: GridMap | None = None,
    color: str = EXPANDED_COLOR,
    alpha: float = 0.4,
    label: str = "expanded",
) -> Any:
    """Mark a search's expanded nodes (world metres, shape (K, 2)), e.g. ``res.stats["expanded_xy"]``.

    Plan with ``record_expanded=True`` (``method="astar"``) to get them; for teaching and debugging.
    Each cell holding an expanded node is tinted ``color`` at ``alpha`` (magenta at 0.4 by
    default, which reads on the near-white, green, rust and grey of the map colours alike), under
    the paths; the legend entry counts the nodes.

    Parameters
    ----------
    points : array_like (K, 2)
    ax : matplotlib Axes, optional
    grid : GridMap, optional
        The map whose cells are tinted; default: the map :func:`plot_map` drew on ``ax``. Without
        one the nodes are drawn as dots.

    Returns
    -------
    matplotlib Axes
    """
    ax = axes_or_new(ax)
    p = np.asarray(points, dtype=float).reshape(-1, 2)
    text = f"{label} ({len(p)})"
    grid = grid if grid is not None else getattr(ax, "_terrapath_map", None)
    if grid is None:
        ax.scatter(
            p[:, 0], p[:, 1], s=9.0, marker="s", color=color, alpha=alpha, linewidths=0, label=text
        )
        return ax
    mask = np.zeros(grid.shape, dtype=bool)
    if len(p):
        inside = np.asarray(grid.in_bounds(p[:, 0], p[:, 1]), dtype=bool)
        cells = np.clip(grid.world_to_cells(p[inside]), 0, [grid.nx - 1, grid.ny - 1])
        mask[cells[:, 1], cells[:, 0]] = True
    ax.imshow(
        _mask_image(mask, color, alpha),
        origin="lower",
        extent=grid.extent,
        interpolation="nearest",
        zorder=1.2,  # over the map, under the contours and the paths
    )
    _legend_patch(ax, color, text, alpha)
    return ax


def plot_scenario(
    scenario: Scenario,
    paths: Mapping[str, Path | PointsLike | None] | None = None,
    ax: Any = None,
    *,
    title: str | None = None,
    crop: bool | float = False,
) -> Any:
    """Map, obstacle fields, start (with heading arrow), goal and optional paths of a scenario.

    ``crop`` shows the mapped area only (see :func:`plot_map`), widened to hold the start, the
    goal and the paths.
    """
    ax = plot_map(
        scenario.grid,
        ax=ax,
        terrain=getattr(scenario, "terrain", None),
        title=title or scenario.name,
        crop=crop,
        legend=False,
    )
    if crop is not False:
        pts = [
            np.asarray(scenario.start, float)[None, :2],
            np.asarray(scenario.goal, float)[None, :2],
        ]
        pts += [
            np.asarray(getattr(p, "xy", p), float)[:, :2]
            for p in (paths or {}).values()
            if p is not None
        ]
        widen_limits(ax, np.vstack(pts), pad=0.03 * max(scenario.grid.size_m))
    sx, sy = scenario.start
    x0, x1 = ax.get_xlim()
    y0, y1 = ax.get_ylim()
    arrow = 0.05 * max(x1 - x0, y1 - y0)
    ax.annotate(
        "",
        xy=(sx + arrow * np.cos(scenario.heading), sy + arrow * np.sin(scenario.heading)),
        xytext=(sx, sy),
        arrowprops={"arrowstyle": "->", "color": "#1060d0", "lw": 1.5},
    )
    plot_paths(paths or {}, ax=ax, start=scenario.start, goal=scenario.goal)
    return ax


def check_image_path(filename: str | FsPath, field: str = "filename") -> FsPath:
    """``filename`` as a path :func:`save_figure` can write, checked before any work is done.

    Its extension must be an image format matplotlib writes (``.png``, ``.svg``, ``.pdf``, ...)
    and no existing part of its folder may be a file; missing folders are made when saving.

    Raises
    ------
    InvalidParameter
        Naming ``field``, the value and what was expected.

    Examples
    --------
    >>> check_image_path("out/speed.png", "--speed-profile").name
    'speed.png'
    >>> check_image_path("speed.txt", "--speed-profile")
    Traceback (most recent call last):
    ...
    terrapath.errors.InvalidParameter: --speed-profile: 'speed.txt' has extension '.txt'; expected an image file (... .png, ...)
    """
    from matplotlib.backend_bases import FigureCanvasBase

    out = FsPath(filename)
    ext = out.suffix.lower()
    kinds = sorted(FigureCanvasBase.get_supported_filetypes())
    if ext[1:] not in kinds:
        raise InvalidParameter(
            f"{field}: {str(filename)!r} has extension {ext or '(none)'!r}; expected an image "
            f"file ({', '.join('.' + k for k in kinds)})"
        )
    if out.is_dir():
        raise InvalidParameter(f"{field}: {str(filename)!r} is a folder; expected an image file")
    for parent in out.parents:
        if parent.exists():
            if not parent.is_dir():
                raise InvalidParameter(
                    f"{field}: {str(filename)!r}: {str(parent)!r} is a file, not a folder"
                )
            break
    return out


def save_figure(ax: Any, filename: str | FsPath, *, dpi: int = 130) -> FsPath:
    """Save the figure holding ``ax`` as PNG (or by extension) and close it; returns the path."""
    out = FsPath(filename)
    if out.parent and not out.parent.exists():
        out.parent.mkdir(parents=True, exist_ok=True)
    fig = ax.figure
    fig.savefig(out, dpi=dpi)
    pyplot().close(fig)
    return out
