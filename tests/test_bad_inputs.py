"""Every bad input a clean error (issue 13): a table of inputs -> error class and message.

Each row builds its bad input in ``tmp_path`` (:mod:`bad_inputs_data`: tiny files that declare
huge sizes, FIFOs, damaged archives) and expects one :class:`~terrapath.errors.TerrapathError`
subclass whose one-line message holds the fragment -- never a ``MemoryError``, a raw NumPy or
Python exception, or a read that blocks. A few rows run the CLI in a fresh process: exit 2, one
line on stderr, no traceback.
"""

from __future__ import annotations

import subprocess
import sys
import threading
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pytest

import bad_inputs_data as bad
import terrapath as tp
from reference import subprocess_env
from terrapath.config import check_finite, options_from, yaml_number
from terrapath.errors import InvalidMap, InvalidParameter, ScenarioError
from terrapath.limits import DEFAULT_MAX_CELLS, ENV_MAX_CELLS, check_cells, max_cells
from terrapath.scenarios.loader import load_obstacle_csv

GRID = tp.GridMap(np.ones((10, 10)))


@dataclass(frozen=True)
class Case:
    """One row: ``call(tmp_path)`` must raise ``error`` with ``fragment`` in its message."""

    id: str
    call: Callable[[Path], object]
    error: type[Exception]
    fragment: str


def _geotiff(folder: Path) -> Path:
    pytest.importorskip("rasterio")
    return bad.huge_geotiff(folder)


def _dem_resampled(folder: Path) -> object:
    path = bad.small_npy(folder)
    path.with_name(path.name + ".yaml").write_text("resolution_m: 1.0\n")
    pytest.importorskip("rasterio")
    return tp.load_dem(path, resolution_m=1e-4)  # 100000 x 100000 cells after resampling


def _write_cost(folder: Path) -> None:
    GRID.cost[0, 0] = 5.0


CASES = [
    # ---- bounded memory: the size a header or a scenario implies, refused before allocating
    Case(
        "npy-header-1e10-cells", lambda t: tp.load_map(bad.huge_npy(t)), InvalidMap, "1e+10 cells"
    ),
    Case(
        "npz-member-1e10-cells", lambda t: tp.load_map(bad.huge_npz(t)), InvalidMap, "cost: shape"
    ),
    Case(
        "dem-npy-1e10-cells",
        lambda t: tp.load_dem(bad.huge_npy(t), resolution_m=1.0),
        InvalidMap,
        "100000 x 100000",
    ),
    Case("geotiff-50000-square", lambda t: tp.load_map(_geotiff(t)), InvalidMap, "50000 x 50000"),
    Case("dem-geotiff-50000-square", lambda t: tp.load_dem(_geotiff(t)), InvalidMap, "2.5e+09"),
    Case("dem-resampled-too-fine", _dem_resampled, InvalidParameter, "resolution_m: 100000 x"),
    Case(
        "png-400-megapixels",
        lambda t: tp.load_map(bad.ros_yaml(t, bad.png_bomb(t).name)),
        InvalidMap,
        "4e+08 cells is more than the limit",
    ),
    Case(
        "pgm-header-1e10-pixels",
        lambda t: tp.load_map(bad.ros_yaml(t, bad.huge_pgm(t).name)),
        InvalidMap,
        "PGM header: height x width: 100000 x 100000",
    ),
    Case("movingai-header-1e10", lambda t: tp.load_map(bad.huge_movingai(t)), InvalidMap, "1e+10"),
    Case(
        "scenario-100-km-at-0.5-m",
        lambda t: tp.load_scenario(
            bad.scenario(t, "{size_m: [100000, 100000], resolution_m: 0.5}")
        ),
        ScenarioError,
        "map.size_m / map.resolution_m: 200000 x 200000",
    ),
    Case(
        "scenario-resolution-1e-9",
        lambda t: tp.load_scenario(bad.scenario(t, "{size_m: [100, 100], resolution_m: 1e-9}")),
        ScenarioError,
        ENV_MAX_CELLS,
    ),
    # ---- anything but a regular file: a FIFO would block the reader forever
    Case("fifo-npy", lambda t: tp.load_map(bad.fifo(t, "pipe.npy")), InvalidMap, "FIFO"),
    Case("fifo-npz", lambda t: tp.load_map(bad.fifo(t, "pipe.npz")), InvalidMap, "FIFO"),
    Case("fifo-movingai", lambda t: tp.load_map(bad.fifo(t, "pipe.map")), InvalidMap, "FIFO"),
    Case("fifo-ros-yaml", lambda t: tp.load_map(bad.fifo(t, "pipe.yaml")), InvalidMap, "FIFO"),
    Case(
        "fifo-ros-image",
        lambda t: tp.load_map(bad.ros_yaml(t, bad.fifo(t, "pipe.png").name)),
        InvalidMap,
        "pipe.png: is a FIFO",
    ),
    Case(
        "fifo-ros-pgm",
        lambda t: tp.load_map(bad.ros_yaml(t, bad.fifo(t, "pipe.pgm").name)),
        InvalidMap,
        "FIFO",
    ),
    Case("fifo-geotiff", lambda t: tp.load_map(bad.fifo(t, "pipe.tif")), InvalidMap, "FIFO"),
    Case("fifo-dem", lambda t: tp.load_dem(bad.fifo(t, "pipe.npy")), InvalidMap, "FIFO"),
    Case("fifo-scenario", lambda t: tp.load_scenario(bad.fifo(t, "s.yaml")), ScenarioError, "FIFO"),
    Case(
        "fifo-obstacle-csv",
        lambda t: load_obstacle_csv(bad.fifo(t, "o.csv")),
        ScenarioError,
        "FIFO",
    ),
    Case(
        "scenario-name-too-long",
        lambda t: tp.load_scenario(str(t / ("s" * 5000 + ".yaml"))),
        ScenarioError,
        "File name too long",
    ),
    Case("directory", lambda t: tp.load_map(t / "."), InvalidMap, "unknown map file extension"),
    Case("directory-npy", lambda t: tp.load_map(_mkdir(t / "d.npy")), InvalidMap, "directory"),
    # ---- arrays
    Case(
        "complex-cost",
        lambda t: tp.GridMap(np.ones((3, 3)) * (1 + 2j)),
        InvalidMap,
        "complex",
    ),
    Case("string-cost", lambda t: tp.GridMap(np.array([["1", "2"]])), InvalidMap, "dtype <U1"),
    Case(
        "complex-layer",
        lambda t: GRID.with_layers(elevation=np.zeros((10, 10), dtype=complex)),
        InvalidMap,
        "complex",
    ),
    Case("resolution-true", lambda t: tp.GridMap(np.ones((2, 2)), True), InvalidMap, "got True"),
    Case("resolution-string", lambda t: tp.GridMap(np.ones((2, 2)), "1.0"), InvalidMap, "'1.0'"),
    Case(
        "resolution-array",
        lambda t: tp.GridMap(np.ones((2, 2)), np.array([1.0, 2.0])),
        InvalidMap,
        "got [1.0, 2.0]",
    ),
    Case("origin-ab", lambda t: tp.GridMap(np.ones((2, 2)), origin="ab"), InvalidMap, "'ab'"),
    Case("origin-12", lambda t: tp.GridMap(np.ones((2, 2)), origin="12"), InvalidMap, "origin"),
    Case(
        "origin-strings",
        lambda t: tp.GridMap(np.ones((2, 2)), origin=("1", "2")),
        InvalidMap,
        "origin",
    ),
    Case(
        "origin-bool", lambda t: tp.GridMap(np.ones((2, 2)), origin=(True, 0)), InvalidMap, "origin"
    ),
    Case("write-grid-cost", _write_cost, ValueError, "read-only"),  # documented: GridMap Notes
    # ---- API
    Case(
        "path-cost-bare-array",
        lambda t: tp.path_cost(np.ones((3, 3)), [[0.5, 0.5], [1.5, 1.5]]),
        InvalidParameter,
        "grid: must be a GridMap",
    ),
    Case(
        "first-blocked-bare-array",
        lambda t: tp.first_blocked(np.ones((3, 3)), [[0.5, 0.5], [1.5, 1.5]]),
        InvalidParameter,
        "got ndarray of shape (3, 3)",
    ),
    Case("from-xy-3-columns", lambda t: tp.Path.from_xy([[1, 2, 3]]), InvalidParameter, "(N, 2)"),
    Case(
        "from-xy-2x3-not-reshaped",
        lambda t: tp.Path.from_xy(np.zeros((2, 3))),
        InvalidParameter,
        "got (2, 3)",
    ),
    Case(
        "from-xy-strings",
        lambda t: tp.Path.from_xy([["a", "b"], ["c", "d"]]),
        InvalidParameter,
        "must be numbers",
    ),
    Case(
        "path-cost-strings",
        lambda t: tp.path_cost(GRID, [["1", "2"], ["3", "4"]]),
        InvalidParameter,
        "must be numbers",
    ),
    Case("load-map-int", lambda t: tp.load_map(5), InvalidParameter, "path: must be a file path"),  # type: ignore[arg-type]
    Case("load-map-none", lambda t: tp.load_map(None), InvalidParameter, "got NoneType"),  # type: ignore[arg-type]
    Case("load-dem-none", lambda t: tp.load_dem(None), InvalidParameter, "file path"),  # type: ignore[arg-type]
    Case("save-map-int", lambda t: tp.save_map(GRID, 5), InvalidParameter, "file path"),  # type: ignore[arg-type]
    Case(
        "numpy-start-one-line",
        lambda t: tp.plan(GRID, np.array([[1.0], [2.0]]), (5.0, 5.0), method="astar"),
        InvalidParameter,
        "start: must be a pair (x, y) in metres, got [[1.0], [2.0]]",
    ),
    # ---- files
    Case("garbled-npz", lambda t: tp.load_map(bad.garbled_npz(t)), InvalidMap, ".npz archive"),
    Case("garbled-npz-dem", lambda t: tp.load_dem(bad.garbled_npz(t)), InvalidMap, ".npz archive"),
    Case(
        "npz-resolution-two-numbers",
        lambda t: tp.load_map(bad.npz_with(t, "r.npz", resolution=np.array([1.0, 2.0]))),
        InvalidMap,
        "resolution: must be a single number (metres), got an array of shape (2,)",
    ),
    Case(
        "npz-crs-two-strings",
        lambda t: tp.load_map(bad.npz_with(t, "c.npz", crs=np.array(["EPSG:4326", "x"]))),
        InvalidMap,
        "crs: must be a single string",
    ),
    Case(
        "npz-crs-number",
        lambda t: tp.load_map(bad.npz_with(t, "n.npz", crs=np.array(4326))),
        InvalidMap,
        "crs: must be a string",
    ),
    Case(
        "npz-object-array", lambda t: tp.load_map(bad.object_npz(t)), InvalidMap, "Python objects"
    ),
    Case(
        "npy-object-array", lambda t: tp.load_map(bad.object_npy(t)), InvalidMap, "Python objects"
    ),
    Case(
        "dem-npy-object-array",
        lambda t: tp.load_dem(bad.object_npy(t), resolution_m=1.0),
        InvalidMap,
        "Python objects",
    ),
    Case(
        "npy-not-numpy",
        lambda t: tp.load_map(_write(t / "p.npy", b"\x80\x04K\x05.")),  # a pickle
        InvalidMap,
        "cannot read NumPy file",
    ),
    Case(
        "path-too-long",
        lambda t: tp.load_map(str(t / ("a" * 5000 + ".npy"))),
        InvalidMap,
        "file name too long",
    ),
    Case("path-nul-byte", lambda t: tp.load_map(str(t / "a\0b.npy")), InvalidMap, "cannot be read"),
    Case("missing-file", lambda t: tp.load_map(t / "nope.npz"), InvalidMap, "file not found"),
    Case("empty-npy", lambda t: tp.load_map(_write(t / "e.npy", b"")), InvalidMap, "empty"),
    # ---- numbers that stay strings
    Case("option-1e", lambda t: check_finite("max_time_s", "1e"), InvalidParameter, "got '1e'"),
    Case("option-quoted-5", lambda t: check_finite("max_time_s", "5"), InvalidParameter, "'5'"),
    Case("option-bool", lambda t: check_finite("max_time_s", True), InvalidParameter, "True"),
]


def _mkdir(path: Path) -> Path:
    path.mkdir()
    return path


def _write(path: Path, data: bytes) -> Path:
    path.write_bytes(data)
    return path


def _call_with_deadline(fn: Callable[[], object], seconds: float = 60.0) -> BaseException | None:
    """Run ``fn`` in a daemon thread: a read that blocks (a FIFO) fails the test, not the run."""
    box: list[BaseException | None] = [None]

    def target() -> None:
        try:
            fn()
        except BaseException as exc:  # handed to the test
            box[0] = exc

    th = threading.Thread(target=target, daemon=True)
    th.start()
    th.join(seconds)
    assert not th.is_alive(), "the call blocked (did it open a FIFO?)"
    return box[0]


@pytest.mark.parametrize("case", CASES, ids=[c.id for c in CASES])
def test_bad_input_is_one_clean_error(case: Case, tmp_path: Path) -> None:
    exc = _call_with_deadline(lambda: case.call(tmp_path))
    assert exc is not None, f"{case.id}: accepted"
    assert isinstance(exc, case.error), f"{case.id}: {type(exc).__name__}: {exc}"
    text = str(exc)
    assert case.fragment in text, text
    assert "\n" not in text, text  # one line (no numpy array repr)
    assert "array(" not in text, text


def test_cells_limit_from_the_environment(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.delenv(ENV_MAX_CELLS, raising=False)
    assert max_cells() == DEFAULT_MAX_CELLS == 250_000_000
    monkeypatch.setenv(ENV_MAX_CELLS, "50")
    with pytest.raises(InvalidMap, match=r"cost: 10 x 10 = 100 cells is more than the limit of 50"):
        tp.GridMap(np.ones((10, 10)))
    assert tp.GridMap(np.ones((5, 10))).shape == (5, 10)
    monkeypatch.setenv(ENV_MAX_CELLS, "2.5e10")  # raised: 10^10 cells pass the check
    assert max_cells() == 25_000_000_000
    assert check_cells(100_000, 100_000, field="shape") == 10**10
    for text in ("abc", "0", "1.5", "-3"):
        monkeypatch.setenv(ENV_MAX_CELLS, text)
        with pytest.raises(InvalidParameter, match=f"{ENV_MAX_CELLS}: must be a whole number"):
            max_cells()


def test_message_names_size_memory_and_how_to_raise(tmp_path: Path) -> None:
    with pytest.raises(InvalidMap) as err:
        tp.load_map(bad.huge_npy(tmp_path))
    text = str(err.value)
    for part in (
        "huge.npy",
        "100000 x 100000 = 1e+10 cells",
        "250000000",
        "373 GiB",
        ENV_MAX_CELLS,
    ):
        assert part in text, text


def test_numbers_in_exponent_notation_are_numbers(tmp_path: Path) -> None:
    """YAML 1.1 reads 1e-3 as a string; wherever a number is expected it is one."""
    from terrapath.search.astar import AStarOptions

    assert yaml_number("1e-3") == 0.001 and yaml_number("-2.5E+2") == -250.0
    assert yaml_number("0.5") == "0.5" and yaml_number("1e") == "1e" and yaml_number("inf") == "inf"
    assert check_finite("max_time_s", "1e-3") == 0.001
    assert options_from(AStarOptions, {"max_time_s": "1e-3"}, "plan").max_time_s == 0.001
    sc = tp.load_scenario(
        bad.scenario(
            tmp_path, "{size_m: [10, 10], resolution_m: 1e-1, terrain: {uniform: 2e0}}", "n.yaml"
        )
    )
    assert sc.grid.shape == (100, 100) and sc.grid.resolution == 0.1


def test_cli_option_in_exponent_notation() -> None:
    from terrapath.cli import _parse_option

    key, value = _parse_option("max_time_s=1e-3")
    assert key == "max_time_s" and check_finite(key, value) == 0.001


def test_valid_inputs_still_load(tmp_path: Path) -> None:
    """The checks refuse only the bad: a normal .npz/.npy, a float resolution and origin."""
    g = tp.GridMap(np.ones((3, 4)), np.float32(0.5), (np.int64(2), 3.5))
    assert (g.resolution, g.origin) == (0.5, (2.0, 3.5))
    tp.save_map(g, tmp_path / "ok.npz")
    assert tp.load_map(tmp_path / "ok.npz") == g
    assert tp.load_map(str(bad.small_npy(tmp_path))).shape == (10, 10)
    assert tp.Path.from_xy([1.0, 2.0]).xy.shape == (1, 2)  # one point


# ---------------------------------------------------------------------------- the CLI
CLI_CASES = [
    ("png-bomb", lambda t: bad.ros_yaml(t, bad.png_bomb(t).name), "4e+08 cells"),
    ("garbled-npz", bad.garbled_npz, ".npz archive"),
    (
        "npz-array-resolution",
        lambda t: bad.npz_with(t, "r.npz", resolution=np.array([1.0, 2.0])),
        "resolution: must be a single number",
    ),
    ("npz-object-array", bad.object_npz, "Python objects"),
    ("huge-npy-header", bad.huge_npy, "1e+10 cells"),
    ("fifo-npy", lambda t: bad.fifo(t, "pipe.npy"), "FIFO"),
    ("fifo-yaml", lambda t: bad.fifo(t, "pipe.yaml"), "FIFO"),
]


@pytest.mark.parametrize(("name", "build", "fragment"), CLI_CASES, ids=[c[0] for c in CLI_CASES])
def test_cli_bad_map_exit_2_one_line(
    name: str, build: Callable[[Path], Path], fragment: str, tmp_path: Path
) -> None:
    path = build(tmp_path)
    proc = subprocess.run(
        [
            sys.executable,
            "-m",
            "terrapath.cli",
            "plan",
            str(path),
            "--start",
            "0.5",
            "0.5",
            "--goal",
            "2",
            "2",
        ],
        capture_output=True,
        text=True,
        timeout=120,
        env=subprocess_env(),
    )
    lines = [ln for ln in proc.stderr.splitlines() if ln.strip()]
    assert proc.returncode == 2, proc.stderr
    assert "Traceback" not in proc.stderr
    assert len(lines) == 1 and lines[0].startswith("terrapath: error: "), proc.stderr
    assert fragment in lines[0], lines[0]
