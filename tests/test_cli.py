"""The ``terrapath`` command: exit codes, one-line errors, outputs."""

from __future__ import annotations

import csv
import json
import subprocess
import sys

import numpy as np
import pytest

from terrapath.cli import main


def run(capsys, *argv):
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


def assert_one_line_error(err: str, *needles: str) -> None:
    lines = [ln for ln in err.splitlines() if ln.strip()]
    assert len(lines) == 1, err
    assert lines[0].startswith("terrapath: error: ")
    assert "Traceback" not in err
    for n in needles:
        assert n in lines[0], (n, lines[0])


def test_plan_builtin_writes_csv_geojson_json(capsys, tmp_path):
    for ext in ("csv", "geojson", "json"):
        out = tmp_path / f"path.{ext}"
        code, stdout, err = run(capsys, "plan", "seed-field", "--out", str(out))
        assert code == 0, err
        assert stdout.count("\n") == 1 and "astar" in stdout and "exact" in stdout
        assert out.exists()
    rows = list(csv.DictReader((tmp_path / "path.csv").open()))
    assert rows[0].keys() == {"x_m", "y_m", "yaw_rad", "direction"}
    gj = json.loads((tmp_path / "path.geojson").read_text())
    line = gj["features"][0]["geometry"]
    assert line["type"] == "LineString" and len(line["coordinates"]) == len(rows)
    js = json.loads((tmp_path / "path.json").read_text())
    assert js["status"] == "exact" and js["cost"] > 0
    # the path starts in the start cell and ends in the goal cell of seed-field
    assert np.allclose(js["xy"][0], [10.5, 10.5]) and np.allclose(js["xy"][-1], [90.5, 90.5])


def test_plan_with_plot_and_option(capsys, tmp_path):
    png = tmp_path / "p.png"
    code, stdout, err = run(
        capsys, "plan", "seed-field", "--plot", str(png), "-o", "heuristic_weight=3"
    )
    assert code == 0, err
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_plan_map_file_requires_start_goal(capsys, tmp_path):
    m = tmp_path / "m.npy"
    np.save(m, np.ones((20, 30)))
    code, _, err = run(capsys, "plan", str(m))
    assert code == 2
    assert_one_line_error(err, "--start", "--goal")
    code, out, err = run(capsys, "plan", str(m), "--start", "1", "1", "--goal", "28", "18")
    assert code == 0, err


def test_no_path_exits_1(capsys, tmp_path):
    cost = np.ones((10, 10))
    cost[:, 5] = np.inf
    m = tmp_path / "wall.npy"
    np.save(m, cost)
    code, out, err = run(capsys, "plan", str(m), "--start", "1", "1", "--goal", "8", "8")
    assert code == 1
    assert "no_path" in out


@pytest.mark.parametrize(
    ("argv", "needles"),
    [
        (["plan", "no-such-scenario"], ["no-such-scenario"]),
        (["plan", "seed-field", "--method", "warp-drive"], ["method", "warp-drive"]),
        (["plan", "seed-field", "-o", "heuristic_wieght=2"], ["heuristic_wieght"]),
        (["plan", "seed-field", "-o", "heuristic_weight=0.5"], ["heuristic_weight", "0.5"]),
        (["plan", "seed-field", "--start", "-5", "10"], ["start", "-5"]),
        (["plan", "seed-field", "--goal", "200", "10"], ["goal", "200"]),
        (["plan", "seed-field", "--out", "path.txt"], ["--out", ".txt"]),
        (["plan"], []),
        (["frobnicate"], []),
    ],
)
def test_invalid_input_exits_2_with_one_line(capsys, argv, needles):
    code, _, err = run(capsys, *argv)
    assert code == 2
    assert_one_line_error(err, *needles)


def test_bad_map_files_exit_2(capsys, tmp_path):
    nan = tmp_path / "nan.npy"
    c = np.ones((5, 5))
    c[2, 3] = np.nan
    np.save(nan, c)
    code, _, err = run(capsys, "plan", str(nan), "--start", "0.5", "0.5", "--goal", "4", "4")
    assert code == 2
    assert_one_line_error(err, "nan")
    empty = tmp_path / "empty.map"
    empty.write_text("")
    code, _, err = run(capsys, "plan", str(empty), "--start", "0.5", "0.5", "--goal", "4", "4")
    assert code == 2
    assert_one_line_error(err, "empty.map")
    code, _, err = run(
        capsys, "plan", str(tmp_path / "missing.npy"), "--start", "0", "0", "--goal", "1", "1"
    )
    assert code == 2
    assert_one_line_error(err, "missing.npy")


def test_start_in_obstacle_exits_2(capsys, tmp_path):
    cost = np.ones((10, 10))
    cost[1, 1] = np.inf
    m = tmp_path / "o.npy"
    np.save(m, cost)
    code, _, err = run(capsys, "plan", str(m), "--start", "1.5", "1.5", "--goal", "8", "8")
    assert code == 2
    assert_one_line_error(err, "start")


def test_show_writes_png(capsys, tmp_path):
    png = tmp_path / "s.png"
    code, out, err = run(capsys, "show", "seed-field", "--plot", str(png))
    assert code == 0, err
    assert png.stat().st_size > 10_000


def test_demo(capsys, tmp_path):
    code, out, err = run(capsys, "demo", "--out", str(tmp_path / "demo"))
    assert code == 0, err
    assert (tmp_path / "demo" / "seed-field.png").exists()
    summary = (tmp_path / "demo" / "summary.md").read_text()
    assert "| astar |" in summary and "exact" in summary
    for name in ("drive.png", "drive.gif", "drive.jsonl"):
        assert (tmp_path / "demo" / name).stat().st_size > 0
    assert "0 collisions" in summary


def test_console_script_entry_point_runs_in_a_new_process():
    proc = subprocess.run(
        [sys.executable, "-m", "terrapath.cli", "plan", "seed-field", "--method", "nope"],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert proc.returncode == 2
    assert_one_line_error(proc.stderr, "nope")


def test_compare_md_csv_and_plot(capsys, tmp_path):
    png = tmp_path / "cmp.png"
    code, out, err = run(
        capsys, "compare", "seed-field", "--methods", "astar", "--runs", "2", "--plot", str(png)
    )
    assert code == 0, err
    assert out.startswith("| method | status |") and "| astar | exact |" in out
    assert png.exists()
    code, out, err = run(
        capsys, "compare", "open-field", "--methods", "astar", "--runs", "1", "--table", "csv"
    )
    assert code == 0, err
    rows = list(csv.DictReader(out.splitlines()))
    assert rows[0]["method"] == "astar" and float(rows[0]["length_m"]) > 0
    assert float(rows[0]["min_clearance_m"]) >= 0


@pytest.mark.parametrize(
    ("argv", "needles"),
    [
        (["compare", "seed-field", "--methods", "astar,nope"], ["--methods", "nope"]),
        (["compare", "seed-field", "--runs", "0"], ["--runs"]),
        (["compare", "seed-field", "--table", "xml"], ["--table"]),
    ],
)
def test_compare_bad_input(capsys, argv, needles):
    code, _, err = run(capsys, *argv)
    assert code == 2
    assert_one_line_error(err, *needles)


def test_plot_with_expanded_cells(capsys, tmp_path):
    png = tmp_path / "exp.png"
    code, _, err = run(capsys, "plan", "maze-yard", "--plot", str(png), "--show-expanded")
    assert code == 0, err
    assert png.exists()
    code, _, err = run(
        capsys, "plan", "maze-yard", "--method", "theta-star", "--show-expanded", "--plot", str(png)
    )
    assert code == 2
    assert_one_line_error(err, "record_expanded")
    code, _, err = run(capsys, "plan", "maze-yard", "--show-expanded")  # nothing to mark
    assert code == 2
    assert_one_line_error(err, "--show-expanded", "--plot")


def test_drive_writes_log_and_plot(capsys, tmp_path):
    log, png = tmp_path / "d.jsonl", tmp_path / "d.png"
    code, out, err = run(
        capsys,
        "drive",
        "seed-field-hidden",
        "--replanner",
        "local",
        "--seed",
        "1",
        "--log",
        str(log),
        "--plot",
        str(png),
    )
    assert code == 0, err
    assert out.startswith("reached") and "collisions" in out
    assert log.stat().st_size > 0 and png.exists()


@pytest.mark.parametrize(
    ("argv", "needles"),
    [
        (["drive", "seed-field", "--replanner", "psychic"], ["--replanner"]),
        (["drive", "seed-field", "--animate", "d.avi"], ["--animate", "d.avi"]),
        (["drive", "nowhere"], ["nowhere"]),
    ],
)
def test_drive_bad_input(capsys, argv, needles):
    code, _, err = run(capsys, *argv)
    assert code == 2
    assert_one_line_error(err, *needles)


def test_plan_option_that_is_no_planner_option_is_one_line(capsys):
    """``-o goal_heading=90`` is not a planner option: one line naming it, exit 2, no traceback."""
    from terrapath.cli import main

    assert main(["plan", "seed-field", "--method", "hybrid-astar", "-o", "goal_heading=90"]) == 2
    err = capsys.readouterr().err
    assert "goal_heading" in err and "Traceback" not in err and len(err.strip().splitlines()) == 1


def test_plan_objective_time_reports_the_drive_time(capsys):
    from terrapath.cli import main

    assert main(["plan", "hill-field", "--method", "astar", "--objective", "time"]) == 0
    line = capsys.readouterr().out.strip()
    assert line.startswith("astar: exact") and ", drive time " in line
    assert main(["plan", "hill-field", "--objective", "fast"]) == 2
    err = [ln for ln in capsys.readouterr().err.splitlines() if ln.strip()]
    assert len(err) == 1 and "--objective" in err[0]
