"""Pictures a user wants to look at: occupancy maps drawn as maps, no warnings, the drive's GIF
and PNG with start, goal, the same colours as the map plots and moving obstacles drawn as moving,
visible expanded cells, files written 0644."""

from __future__ import annotations

import os
import stat
import warnings
from pathlib import Path

import matplotlib
import numpy as np
import pytest

matplotlib.use("Agg")

import matplotlib.pyplot as plt
from matplotlib.collections import LineCollection
from matplotlib.colors import to_rgba

import terrapath as tp
from terrapath import viz
from terrapath.drive import drive
from terrapath.scenarios import from_map, scenario_from_dict
from terrapath.search.planner import plan_scenario
from terrapath.viz import animate
from terrapath.viz.plot import (
    EXPANDED_COLOR,
    FREE_COLOR,
    LETHAL_COLOR,
    UNKNOWN_COLOR,
    map_classes,
    mapped_box,
)

DATA = Path(__file__).resolve().parents[1] / "data" / "ros"
TB3 = DATA / "turtlebot3" / "map.yaml"


def strict(fn):
    """``fn()`` with every warning an error (no plot may warn)."""
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        return fn()


def legend_texts(ax) -> list[str]:
    leg = ax.get_legend()
    return [t.get_text() for t in leg.get_texts()] if leg is not None else []


def colours(image) -> np.ndarray:
    """The RGBA colours an image draws its cells with (scalar images through their cmap)."""
    arr = image.get_array()
    return np.asarray(arr if arr.ndim == 3 else image.to_rgba(arr), dtype=float)


def colorbars(ax) -> list:
    return [a for a in ax.figure.axes if a is not ax]


def rgba_at(image, iy: int, ix: int) -> np.ndarray:
    """RGBA of cell (ix, iy) as an image of the axes draws it (scalar images through their cmap)."""
    arr = image.get_array()
    if arr.ndim == 3:
        return np.asarray(arr[iy, ix], dtype=float)
    return np.asarray(image.to_rgba(arr[iy : iy + 1, ix : ix + 1])[0, 0], dtype=float)


@pytest.fixture(scope="module")
def tb3():
    return tp.load_map(TB3)


@pytest.fixture(scope="module")
def movingai_grid(tmp_path_factory):
    # a Moving AI map: a solid margin ('@') around a room with a pillar
    rows = ["@" * 24] * 4 + ["@@@@" + "." * 14 + "@" * 6] * 8 + ["@" * 24] * 4
    rows[7] = "@@@@" + "." * 5 + "TT" + "." * 7 + "@" * 6
    path = tmp_path_factory.mktemp("mai") / "room.map"
    path.write_text("type octile\nheight 16\nwidth 24\nmap\n" + "\n".join(rows) + "\n")
    return tp.load_map(path)


# --- occupancy maps drawn as maps ---------------------------------------------------------


def test_ros_map_is_drawn_as_a_map(tb3):
    lethal, unknown = map_classes(tb3)
    assert unknown.sum() > 0.5 * unknown.size  # the TurtleBot3 world: mostly unmapped space
    assert set(np.unique(tb3.cost[unknown])) == {10.0}  # load_map's default unknown_cost
    ax = strict(lambda: viz.plot_map(tb3))
    try:
        assert legend_texts(ax) == ["free (cost 1)", "unknown (cost 10)", "lethal"]
        assert colorbars(ax) == []  # one known cost: no colour bar
        base, unk_img, lethal_img = ax.images
        free = np.argwhere(~lethal & ~unknown)[0]
        wall = np.argwhere(lethal)[0]
        void = np.argwhere(unknown)[0]
        assert np.allclose(rgba_at(base, *free), to_rgba(FREE_COLOR))
        assert np.allclose(rgba_at(unk_img, *void), to_rgba(UNKNOWN_COLOR))
        assert rgba_at(unk_img, *free)[3] == 0.0  # transparent off the unknown cells
        assert np.allclose(rgba_at(lethal_img, *wall), to_rgba(LETHAL_COLOR))
    finally:
        plt.close(ax.figure)


def test_movingai_map_has_no_colour_bar_and_crops_to_the_room(movingai_grid):
    g = movingai_grid
    ax = strict(lambda: viz.plot_map(g, crop=1.0))
    try:
        assert legend_texts(ax) == ["free (cost 1)", "lethal"]
        assert colorbars(ax) == []
        # the room: columns 4..17, rows 4..11 (row 0 south), plus 1 m
        assert ax.get_xlim() == pytest.approx((3.0, 19.0))
        assert ax.get_ylim() == pytest.approx((3.0, 13.0))
    finally:
        plt.close(ax.figure)


def test_crop_keeps_every_mapped_cell_in_view(tb3):
    _, unknown = map_classes(tb3)
    x0, x1, y0, y1 = mapped_box(tb3)
    ex = tb3.extent
    assert ex[0] <= x0 < x1 <= ex[1] and ex[2] <= y0 < y1 <= ex[3]
    assert (x1 - x0) * (y1 - y0) < 0.25 * tb3.size_m[0] * tb3.size_m[1]
    iy, ix = np.nonzero(~unknown)
    centres = tb3.cells_to_world(ix, iy)
    r = tb3.resolution / 2
    assert centres[:, 0].min() - r >= x0 and centres[:, 0].max() + r <= x1
    assert centres[:, 1].min() - r >= y0 and centres[:, 1].max() + r <= y1
    # the scenario plot widens the crop to hold the start and goal
    scn = from_map(tb3, name="tb3", start=(-2.0, -0.5), goal=(1.8, 0.5))
    ax = strict(lambda: viz.plot_scenario(scn, crop=True))
    try:
        assert ax.get_xlim() == pytest.approx((x0, x1)) and ax.get_ylim() == pytest.approx((y0, y1))
        assert {"start", "goal", "lethal", "unknown (cost 10)"} <= set(legend_texts(ax))
    finally:
        plt.close(ax.figure)
    far = from_map(tb3, name="tb3", start=(-8.0, -8.0), goal=(1.8, 0.5))
    ax = viz.plot_scenario(far, crop=True)
    assert ax.get_xlim()[0] < -8.0 and ax.get_ylim()[0] < -8.0
    plt.close(ax.figure)


def test_drive_pictures_crop_to_the_mapped_area_and_the_drive(tb3, tmp_path):
    scn = from_map(tb3, name="tb3", start=(-1.725, -1.025), goal=(1.725, 1.025))
    scn = scn.with_vehicle(tp.vehicle_preset("turtlebot3"))
    log = drive(scn, replanner="full", threaded=False, max_time_s=60.0)
    x0, x1, y0, y1 = mapped_box(tb3)
    ax = strict(lambda: animate.plot_drive(log, scn, crop=True))
    try:
        (a0, a1), (b0, b1) = ax.get_xlim(), ax.get_ylim()
        assert (a1 - a0) * (b1 - b0) < 0.25 * tb3.size_m[0] * tb3.size_m[1]  # cropped
        assert a0 <= x0 + 1e-9 and a1 >= x1 - 1e-9 and b0 <= y0 + 1e-9 and b1 >= y1 - 1e-9
        p = log.poses
        assert a0 <= p[:, 0].min() and p[:, 0].max() <= a1  # the whole drive stays in view
        assert b0 <= p[:, 1].min() and p[:, 1].max() <= b1
    finally:
        plt.close(ax.figure)
    gif = animate.animate_drive(log, scn, tmp_path / "d.gif", max_frames=3, crop=True)
    assert gif.stat().st_size > 0


def test_varying_costs_keep_the_colour_bar_and_unknown_is_grey():
    cost = np.linspace(1.0, 5.0, 12 * 20).reshape(12, 20)
    cost[2:4, 2:6] = np.inf
    unknown = np.zeros(cost.shape, dtype=bool)
    unknown[8:, 14:] = True
    ax = strict(lambda: viz.plot_map(tp.GridMap(cost), unknown=unknown))
    try:
        assert len(colorbars(ax)) == 1
        texts = legend_texts(ax)
        assert "lethal" in texts and any(t.startswith("unknown (cost") for t in texts)
        assert not any(t.startswith("free") for t in texts)  # the colour bar explains the cost
        # the colour bar spans the known costs only
        base = ax.images[0]
        known = ~unknown & np.isfinite(cost)
        assert base.norm.vmax == pytest.approx(cost[known].max())
    finally:
        plt.close(ax.figure)
    with pytest.raises(tp.InvalidParameter, match="unknown: must be a mask"):
        viz.plot_map(tp.GridMap(cost), unknown=np.zeros((3, 3), bool))


def test_expanded_cells_are_tinted_and_counted():
    scn = tp.load_scenario("maze-yard")
    res = plan_scenario(scn, method="astar", record_expanded=True)
    xy = res.stats["expanded_xy"]
    ax = strict(lambda: viz.plot_scenario(scn, {"astar": res.path}))
    try:
        strict(lambda: viz.plot_expanded(xy, ax=ax))
        ax.legend()
        assert f"expanded ({len(xy)})" in legend_texts(ax)
        img = np.asarray(ax.images[-1].get_array())
        cells = scn.grid.world_to_cells(xy)
        assert np.allclose(img[cells[:, 1], cells[:, 0]], to_rgba(EXPANDED_COLOR, 0.4))
        assert (img[..., 3] > 0).sum() == len(np.unique(cells, axis=0))
        # drawn over the map, under the paths
        (line,) = [ln for ln in ax.lines if ln.get_label() == "astar"]
        assert ax.images[0].get_zorder() < ax.images[-1].get_zorder() < line.get_zorder()
    finally:
        plt.close(ax.figure)
    ax = viz.plot_expanded(xy)  # no map on the axes: dots
    assert len(ax.collections) == 1
    plt.close(ax.figure)


@pytest.mark.parametrize("name", ["seed-field", "hill-field", "maze-yard"])
def test_scenario_plots_do_not_warn(name):
    scn = tp.load_scenario(name)
    ax = strict(lambda: viz.plot_scenario(scn))
    ax.figure.canvas.draw()
    plt.close(ax.figure)


# --- the drive's PNG and GIF -------------------------------------------------------------


@pytest.fixture(scope="module")
def animal_drive():
    """A short drive past a hidden post, an animal walking across the route."""
    scn = scenario_from_dict(
        {
            "map": {"size_m": [40, 16], "terrain": {"uniform": 1.0}},
            "obstacles": [{"shape": "rectangle", "center": [20.0, 3.0], "size": 2}],
            "hidden_obstacles": [{"shape": "rectangle", "center": [14.0, 8.0], "size": 1}],
            "moving_obstacles": [
                {
                    "shape": "circle",
                    "center": [26.0, 2.0],
                    "radius": 0.8,
                    "waypoints": [[26.0, 14.0]],
                    "speed_mps": 1.5,
                    "loop": True,
                }
            ],
            "start": {"x": 3.0, "y": 8.0, "heading_deg": 0},
            "goal": {"x": 37.0, "y": 8.0},
        }
    )
    log = drive(scn, replanner="full", threaded=False, max_time_s=40.0)
    return scn, log


def test_plot_drive_draws_the_animal_as_a_track_not_a_wall(animal_drive):
    scn, log = animal_drive
    ax = strict(lambda: animate.plot_drive(log, scn))
    try:
        texts = legend_texts(ax)
        assert {"start", "goal", "driven", "moving obstacle (fading track)"} <= set(texts)
        # the same map picture as plot_map: the first image is plot_map's base image
        ref = viz.plot_map(scn.grid, terrain=scn.terrain, colorbar=False)
        assert np.array_equal(colours(ax.images[0]), colours(ref.images[0]))
        plt.close(ref.figure)
        # every cell the animal ever covered is lethal in the log's true map, but none of them
        # (where it is not now) is drawn as an obstacle
        from terrapath.drive.sensor import moving_obstacles_of
        from terrapath.maps.obstacles import rasterize_all

        animal = moving_obstacles_of(scn)
        now = rasterize_all(scn.grid, [m.at(float(log.times[-1])) for m in animal])
        trail = np.asarray(log.true_grid.lethal) & ~animate._static_lethal_at(scn, log, np.inf)
        assert trail.sum() > now.sum() > 0
        overlay = np.asarray(ax.images[-1].get_array())
        assert (overlay[trail & ~now, 3] == 0).all()
        assert np.allclose(overlay[now], to_rgba(animate.MOVING_COLOR, 0.85))
        # the track: a line collection fading from faint (the start) to strong (the end)
        (track,) = [c for c in ax.collections if isinstance(c, LineCollection)]
        alphas = track.get_colors()[:, 3]
        assert alphas[0] < 0.2 < 0.85 < alphas[-1]
    finally:
        plt.close(ax.figure)


def test_gif_frames_have_start_goal_footprint_and_the_png_colours(
    animal_drive, tmp_path, monkeypatch
):
    pytest.importorskip("PIL")
    scn, log = animal_drive
    seen = []
    grab = animate._BlitPillowWriter.grab_frame

    def spy(self, **kw):
        ax = self.fig.axes[0]
        body = [p for p in ax.patches if p.get_label() == "vehicle (to scale)"]
        seen.append(
            {
                "labels": {ln.get_label() for ln in ax.lines},
                "legend": [t.get_text() for t in self.fig.legends[0].get_texts()],
                "body": body[0].get_xy() if body else None,
                "base": colours(ax.images[0]),
            }
        )
        return grab(self, **kw)

    monkeypatch.setattr(animate._BlitPillowWriter, "grab_frame", spy)
    out = strict(lambda: animate.animate_drive(log, scn, tmp_path / "d.gif", max_frames=5))
    from PIL import Image

    with Image.open(out) as im:
        assert im.n_frames == 5
    assert len(seen) == 5
    ref = viz.plot_map(scn.grid, terrain=scn.terrain, colorbar=False)
    v = scn.vehicle
    for f in seen:
        assert {"start", "goal", "driven", "sensor"} <= f["labels"]
        assert {"start", "goal", "vehicle (to scale)", "moving obstacle (fading track)"} <= set(
            f["legend"]
        )
        assert np.array_equal(f["base"], colours(ref.images[0]))
        c = np.asarray(f["body"])[:4]
        sides = np.hypot(*np.diff(np.vstack([c, c[:1]]), axis=0).T)
        assert sides[[0, 2]] == pytest.approx([v.length_m] * 2)
        assert sides[[1, 3]] == pytest.approx([v.width_m] * 2)
    plt.close(ref.figure)


# --- files written 0644 ------------------------------------------------------------------


@pytest.fixture
def umask022():
    old = os.umask(0o022)
    yield
    os.umask(old)


def mode(path) -> int:
    return stat.S_IMODE(os.stat(path).st_mode)


def test_saved_files_are_0644(umask022, tmp_path, animal_drive):
    from terrapath.viz.sweeps import save_sweep_plots

    rows = [
        {"method": m, "status": "ok", "time_ms": t, "cost": 2.0 * t}
        for m, t in (("astar", 1.0), ("astar", 2.0), ("theta-star", 3.0))
    ]
    pngs = save_sweep_plots(rows, tmp_path / "sweep", x=None, metrics=["time_ms", "cost"])
    fig = viz.save_figure(viz.plot_map(tp.GridMap(np.ones((4, 4)))), tmp_path / "m.png")
    scn, log = animal_drive
    gif = animate.animate_drive(log, scn, tmp_path / "d.gif", max_frames=2)
    res = plan_scenario(scn, method="astar")
    from terrapath.path.export import save_path

    geo = save_path(res.path, tmp_path / "p.geojson", result=res)
    for p in [*pngs, fig, gif, geo]:
        assert mode(p) == 0o644, (p, oct(mode(p)))
    assert not [p for p in (tmp_path / "sweep").iterdir() if p.name.startswith(".")]
