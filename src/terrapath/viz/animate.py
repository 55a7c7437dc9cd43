"""Drive animations and plots (the report's Figures 14, 22 and 27, animated).

:func:`animate_drive` writes a GIF (matplotlib's ``PillowWriter``) or, when ``ffmpeg`` is on the
``PATH``, an MP4 (``FFMpegWriter``) showing the vehicle's body rectangle to scale, the sensor
cone, the start and the goal, the path being followed and the earlier ones (faint), over the map
drawn as :func:`~terrapath.viz.plot_map` draws it for the PNGs (the same colours, relief and
obstacle fields). Static obstacles seen so far are black like the map's, those present but not
yet seen red; a moving obstacle is drawn where it is (purple) with its track of the last
:data:`TRACK_FADE_S` seconds fading behind it, never as a wall. :func:`plot_drive` draws the
static summary the same way: the map and the obstacles seen, the moving obstacles' tracks over
the whole drive, the driven trajectory, every path followed and the re-plan points.
"""

from __future__ import annotations

import math
import shutil
from pathlib import Path as FsPath
from typing import TYPE_CHECKING, Any

import numpy as np

from ..errors import InvalidParameter
from .plot import axes_or_new, plot_map, plot_paths, pyplot, widen_limits

if TYPE_CHECKING:
    from ..drive.log import DriveLog
    from ..drive.sensor import MovingObstacle
    from ..maps.grid import GridMap
    from ..scenarios.loader import Scenario

__all__ = ["HIDDEN_RGBA", "MOVING_COLOR", "TRACK_FADE_S", "animate_drive", "plot_drive"]


def _known_at(scenario: Scenario, log: DriveLog, t: float) -> np.ndarray:
    """Known cost array at time ``t`` (the scenario's map plus the log's changes up to ``t``)."""
    cost = np.array(scenario.grid.cost)
    for tc, cells, costs in log.map_changes:
        if tc > t:
            break
        cost[cells[:, 1], cells[:, 0]] = costs
    return cost


#: A hidden obstacle present but not yet seen: translucent red.
HIDDEN_RGBA = (0.85, 0.15, 0.15, 0.75)
#: A moving obstacle (the report's animal): purple, its track fading into the past.
MOVING_COLOR = "#7b2fbe"
#: Seconds of a moving obstacle's track shown behind it in an animation.
TRACK_FADE_S = 20.0


def _static_lethal_at(scenario: Scenario, log: DriveLog, t: float) -> np.ndarray:
    """True static lethal cells at ``t``: the map, the hidden obstacles, the roulette's so far
    (never the moving obstacles: they are drawn as moving, :func:`_moving_track`)."""
    from ..maps.obstacles import RectangleObstacle, rasterize_all

    grid = scenario.grid
    lethal = np.array(grid.lethal) | rasterize_all(grid, scenario.hidden_obstacles)
    for e in log.events:
        if e.get("kind") == "roulette" and e["time"] <= t:
            lethal |= RectangleObstacle(tuple(e["center"]), e["size_m"], 1.0).rasterize(grid)
    return lethal


def _overlay(
    grid: GridMap, known_lethal: np.ndarray, static_true: np.ndarray, moving_now: np.ndarray
) -> np.ndarray:
    """RGBA image over :func:`~terrapath.viz.plot_map` of the map: the static obstacles seen
    (black, as the map's lethal cells), those present but not yet seen (red) and the moving
    obstacles where they are now (purple); transparent elsewhere.

    Known lethal cells that no static obstacle covers are a moving obstacle's last-seen cells:
    they are left out (the obstacle is drawn where it is, never as a wall).
    """
    from matplotlib.colors import to_rgba

    from .plot import LETHAL_COLOR

    img = np.zeros((*grid.shape, 4))
    img[known_lethal & static_true & ~grid.lethal] = to_rgba(LETHAL_COLOR)
    img[static_true & ~known_lethal] = HIDDEN_RGBA
    img[moving_now] = to_rgba(MOVING_COLOR, 0.85)
    return img


def _moving_track(moving: list[MovingObstacle], t0: float, t1: float) -> tuple[list, list]:
    """Segments and RGBA colours of the moving obstacles' tracks over ``[t0, t1]``: the anchor
    every 0.25 s, the alpha fading from 0.9 (at ``t1``) to 0.15 (at ``t0``)."""
    from matplotlib.colors import to_rgba

    segs: list[np.ndarray] = []
    cols: list[tuple[float, ...]] = []
    if t1 <= t0 or not moving:
        return segs, cols
    ts = np.linspace(t0, t1, max(2, math.ceil((t1 - t0) / 0.25) + 1))
    age = (t1 - ts[1:]) / (t1 - t0)
    alphas = 0.15 + 0.75 * (1.0 - age)
    r, g, b, _ = to_rgba(MOVING_COLOR)
    for m in moving:
        xy = np.array([m.anchor_at(float(t)) for t in ts])
        segs.extend(np.stack([xy[:-1], xy[1:]], axis=1))
        cols.extend((r, g, b, float(a)) for a in alphas)
    return segs, cols


def _legend_entries(ax: Any, *, hidden: bool, moving: bool) -> None:
    """Legend proxies of the drive's obstacle colours."""
    if hidden:
        ax.fill([], [], color=HIDDEN_RGBA[:3], alpha=HIDDEN_RGBA[3], label="not yet seen")
    if moving:
        ax.plot([], [], color=MOVING_COLOR, lw=2.0, label="moving obstacle (fading track)")


def _crop_to_drive(ax: Any, log: DriveLog, scenario: Scenario) -> None:
    """After ``plot_map(..., crop=...)``: widen the mapped area to hold the start, the goal,
    the driven poses and every path followed."""
    pts = [np.asarray(scenario.start, float)[None, :2], np.asarray(scenario.goal, float)[None, :2]]
    if len(log.poses):
        pts.append(np.asarray(log.poses, float)[:, :2])
    pts += [np.asarray(xy, float)[:, :2] for _, xy in log.paths]
    widen_limits(ax, np.vstack(pts), pad=0.03 * max(scenario.grid.size_m))


def plot_drive(
    log: DriveLog,
    scenario: Scenario,
    ax: Any = None,
    *,
    title: str | None = None,
    crop: bool | float = False,
) -> Any:
    """Static view of a drive: final known map, trajectory, paths followed, re-plan points.

    The map is drawn as :func:`~terrapath.viz.plot_scenario` draws it (the same colours and
    obstacle fields), with the static obstacles seen on the way in black and those never seen
    in red. A moving obstacle is drawn as moving: its track over the drive fading into the
    past and its shape where it was at the end, never as a wall.

    Parameters
    ----------
    log : DriveLog
    scenario : Scenario
    ax : matplotlib Axes, optional
    crop : bool or float
        Show only the mapped area (see :func:`~terrapath.viz.plot_map`), widened to hold the
        start, the goal, the driven line and the paths.

    Returns
    -------
    matplotlib Axes
    """
    from matplotlib.collections import LineCollection

    from ..drive.sensor import moving_obstacles_of
    from ..maps.obstacles import rasterize_all

    ax = axes_or_new(ax)
    grid = scenario.grid
    t_end = float(log.times[-1]) if len(log.times) else 0.0
    known_lethal = np.isinf(_known_at(scenario, log, np.inf))
    static_true = _static_lethal_at(scenario, log, np.inf)
    moving = moving_obstacles_of(scenario)
    plot_map(grid, ax=ax, terrain=scenario.terrain, colorbar=False, legend=False, crop=crop)
    if crop is not False:
        _crop_to_drive(ax, log, scenario)
    moving_now = rasterize_all(grid, [m.at(t_end) for m in moving]) if moving else None
    ax.imshow(
        _overlay(
            grid,
            known_lethal,
            static_true,
            moving_now if moving_now is not None else np.zeros(grid.shape, bool),
        ),
        origin="lower",
        extent=grid.extent,
        interpolation="nearest",
    )
    segs, cols = _moving_track(moving, 0.0, t_end)
    if segs:
        ax.add_collection(LineCollection(segs, colors=cols, linewidths=2.5, zorder=2.5))
    _legend_entries(ax, hidden=bool((static_true & ~known_lethal).any()), moving=bool(moving))
    for i, (_, xy) in enumerate(log.paths):
        xy = np.asarray(xy)
        last = i == len(log.paths) - 1
        ax.plot(
            xy[:, 0],
            xy[:, 1],
            color="#1f77b4" if last else "#7f7f7f",
            lw=1.0 if last else 0.6,
            alpha=1.0 if last else 0.6,
            label="last path" if last else ("earlier paths" if i == 0 else None),
        )
    p = log.poses
    ax.plot(p[:, 0], p[:, 1], color="#ff7f0e", lw=1.8, label="driven")
    if log.replans:
        idx = np.searchsorted(log.times, [r.time for r in log.replans]).clip(0, len(p) - 1)
        ax.plot(
            p[idx, 0],
            p[idx, 1],
            "o",
            ms=5,
            mfc="none",
            mec="#d62728",
            label=f"re-plans ({len(log.replans)})",
        )
    plot_paths({}, ax=ax, start=scenario.start, goal=scenario.goal, legend=False)
    ax.set_title(
        title or f"{log.scenario}: {log.replanner}, {log.outcome} in {log.drive_time_s:.1f} s"
    )
    ax.legend(loc="lower right", fontsize=7, framealpha=0.85)
    return ax


def animate_drive(
    log: DriveLog,
    scenario: Scenario,
    path: str | FsPath,
    fps: int = 10,
    *,
    max_frames: int = 150,
    dpi: int = 80,
    sensor: Any = None,
    crop: bool | float = False,
) -> FsPath:
    """Write an animation of a drive to ``path`` (``.gif``, or ``.mp4`` with ffmpeg).

    Parameters
    ----------
    log : DriveLog
    scenario : Scenario
        The scenario that was driven (for the map, the hidden and moving obstacles).
    path : str or path
        Output file; the extension picks the writer.
    fps : int, default 10
        Frames per second.
    max_frames : int, default 150
        The log is subsampled to at most this many frames (the last step is always shown), so
        a drive of any length renders in seconds.
    dpi : int, default 80
    sensor : SensorOptions or mapping, optional
        The sensor cone drawn; default: the options recorded in the log.
    crop : bool or float
        As :func:`plot_drive`'s: the mapped area, the start, the goal and the drive only.

    Returns
    -------
    pathlib.Path

    Raises
    ------
    InvalidParameter
        An extension other than ``.gif`` / ``.mp4``, or ``.mp4`` without ``ffmpeg`` on the PATH.
    """
    import matplotlib.animation as animation

    from ..drive.options import SensorOptions
    from ..drive.sensor import Sensor, moving_obstacles_of
    from ..motion.primitives import body_corners

    out = FsPath(path)
    ext = out.suffix.lower()
    if ext == ".gif":
        writer: Any = _BlitPillowWriter(fps=fps)
    elif ext == ".mp4":
        if shutil.which("ffmpeg") is None:
            raise InvalidParameter(
                f"path: {str(out)!r}: writing .mp4 needs ffmpeg on the PATH; use a .gif file"
            )
        writer = animation.FFMpegWriter(fps=fps)
    else:
        raise InvalidParameter(
            f"path: extension {ext or '(none)'!r} of {str(out)!r} is not supported; expected .gif or .mp4"
        )
    if not isinstance(fps, int) or fps < 1:
        raise InvalidParameter(f"fps: must be an integer >= 1, got {fps!r}")
    if sensor is None:
        sensor = log.options.get("sensor") or {}
    sopts = sensor if isinstance(sensor, SensorOptions) else SensorOptions(**dict(sensor))
    grid = scenario.grid
    cone = Sensor(grid, sopts)
    moving = moving_obstacles_of(scenario)
    n = len(log.times)
    frames = np.unique(np.linspace(0, n - 1, min(max_frames, n)).round().astype(int))

    plt = pyplot()
    from matplotlib.collections import LineCollection
    from matplotlib.patches import Polygon

    from ..maps.obstacles import rasterize_all

    fig, ax = plt.subplots(figsize=(5.4, 6.0))
    # The static map exactly as the PNGs draw it (plot_map: colours, relief, obstacle fields),
    # drawn once; each frame draws only the moving artists over it (blitting).
    plot_map(grid, ax=ax, terrain=scenario.terrain, colorbar=False, legend=False, crop=crop)
    if crop is not False:
        _crop_to_drive(ax, log, scenario)
    no_cells = np.zeros(grid.shape, dtype=bool)
    ov = ax.imshow(
        _overlay(grid, grid.lethal, grid.lethal, no_cells),
        origin="lower",
        extent=grid.extent,
        interpolation="nearest",
        zorder=1.1,
    )
    hidden_any = bool((_static_lethal_at(scenario, log, np.inf) & ~grid.lethal).any())
    _legend_entries(ax, hidden=hidden_any, moving=bool(moving))
    tracks = LineCollection([], linewidths=2.5, zorder=2.5)
    ax.add_collection(tracks)
    (old_line,) = ax.plot([], [], color="#7f7f7f", lw=0.6, alpha=0.7)
    (cur_line,) = ax.plot([], [], color="#1f77b4", lw=1.2, label="path")
    (trail,) = ax.plot([], [], color="#ff7f0e", lw=1.6, label="driven")
    (cone_line,) = ax.plot([], [], color="#3050ff", lw=1.0, alpha=0.9, label="sensor")
    # the body rectangle to scale, and a dot at its rear axle that reads on a large map
    body = Polygon(
        np.zeros((4, 2)),
        closed=True,
        fc=(1.0, 1.0, 1.0, 0.6),
        ec="#000000",
        lw=1.0,
        zorder=3,
        label="vehicle (to scale)",
    )
    ax.add_patch(body)
    (axle,) = ax.plot([], [], "o", color="#000000", ms=2.5, zorder=3.1)
    plot_paths({}, ax=ax, start=scenario.start, goal=scenario.goal, legend=False)
    # the legend below the axes: static (drawn once), never over the moving artists
    handles, labels = ax.get_legend_handles_labels()
    fig.legend(handles, labels, loc="lower center", fontsize=6.5, ncol=3, frameon=False)
    title = ax.set_title("", fontsize=9)
    path_times = np.array([t for t, _ in log.paths]) if log.paths else np.zeros(0)

    def draw(i: int) -> tuple[Any, ...]:
        t = float(log.times[i])
        known = np.isinf(_known_at(scenario, log, t))
        now = rasterize_all(grid, [m.at(t) for m in moving]) if moving else no_cells
        ov.set_data(_overlay(grid, known, _static_lethal_at(scenario, log, t), now))
        segs, cols = _moving_track(moving, max(0.0, t - TRACK_FADE_S), t)
        tracks.set_segments(segs)
        tracks.set_color(cols if cols else "none")
        k = int(np.searchsorted(path_times, t, side="right")) - 1
        if k >= 0:
            xy = np.asarray(log.paths[k][1])
            cur_line.set_data(xy[:, 0], xy[:, 1])
            if k > 0:
                olds = [np.vstack([np.asarray(p), [np.nan, np.nan]]) for _, p in log.paths[:k]]
                o = np.vstack(olds)
                old_line.set_data(o[:, 0], o[:, 1])
        trail.set_data(log.poses[: i + 1, 0], log.poses[: i + 1, 1])
        pose = log.poses[i]
        body.set_xy(body_corners(scenario.vehicle, pose))
        axle.set_data([pose[0]], [pose[1]])
        cz = cone.cone_outline(pose)
        cone_line.set_data(cz[:, 0], cz[:, 1])
        title.set_text(
            f"{log.replanner}: t = {t:5.1f} s, v = {log.speeds[i]:.2f} m/s, "
            f"{sum(r.time <= t for r in log.replans)} re-plans"
        )
        return ov, tracks, old_line, cur_line, trail, cone_line, body, axle, title

    fig.tight_layout(rect=(0.0, 0.1, 1.0, 0.97))
    dynamic = draw(int(frames[0]))
    if out.parent and not out.parent.exists():
        out.parent.mkdir(parents=True, exist_ok=True)
    try:
        with writer.saving(fig, str(out), dpi):
            if isinstance(writer, _BlitPillowWriter):
                # Blitting: draw the static parts once, then only the moving artists per frame.
                for a in dynamic:
                    a.set_animated(True)
                fig.canvas.draw()
                writer.background = fig.canvas.copy_from_bbox(fig.bbox)
                writer.artists = dynamic
            for i in frames:
                draw(int(i))
                writer.grab_frame()
    finally:
        plt.close(fig)
    return out


def _blit_writer_base() -> type:
    from matplotlib.animation import PillowWriter

    return PillowWriter


class _BlitPillowWriter(_blit_writer_base()):  # type: ignore[misc]
    """``PillowWriter`` that grabs blitted frames (static background drawn once).

    Falls back to the plain ``PillowWriter.grab_frame`` (a full redraw) when the background
    was not prepared or this matplotlib's writer keeps its frames differently.
    """

    background: Any = None
    artists: tuple[Any, ...] = ()

    def grab_frame(self, **savefig_kwargs: Any) -> None:
        frames = getattr(self, "_frames", None)
        if self.background is None or frames is None:
            super().grab_frame(**savefig_kwargs)
            return
        from PIL import Image

        canvas = self.fig.canvas
        canvas.restore_region(self.background)
        for a in self.artists:
            self.fig.draw_artist(a)
        buf = canvas.buffer_rgba()
        h, w = buf.shape[:2]
        frames.append(Image.frombuffer("RGBA", (w, h), bytes(buf), "raw", "RGBA", 0, 1))
