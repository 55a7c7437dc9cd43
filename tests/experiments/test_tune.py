"""tune: plan with each value, drive each plan, keep the least drive time (the report's 4.4.3);
and the sweep/tune CLI handlers."""

from __future__ import annotations

import argparse
import dataclasses

import pytest

from terrapath.drive.simulator import drive
from terrapath.errors import InvalidParameter, ScenarioError
from terrapath.experiments.cli import add_sweep_parsers, cmd_sweep, cmd_tune
from terrapath.experiments.tune import parse_values, tune
from terrapath.scenarios import PlannerConfig, load_scenario

VALUES = [0.0, 3.8, 20.0]


def test_tune_picks_the_least_drive_time_of_independent_drives():
    res = tune("seed-field", "turn_penalty", VALUES, seeds=[0])
    assert res.method == "steering-lattice"  # seed-field's astar has no turn penalty
    assert [r.value for r in res.rows] == VALUES
    # Oracle: drive each value's plan directly.
    base = load_scenario("seed-field")
    times = []
    for v in VALUES:
        scn = dataclasses.replace(
            base, planner=PlannerConfig("steering-lattice", {"turn_penalty_per_rad": v})
        )
        log = drive(scn, "full", seed=0, threaded=False)  # tune drives car-like methods with "full"
        assert log.outcome == "reached"
        times.append(log.drive_time_s)
    assert [r.drive_time_s for r in res.rows] == pytest.approx(times)
    assert res.best_value == VALUES[times.index(min(times))]
    assert res.best.drive_time_s == min(times)
    table = res.table()
    assert table.count("\n") == len(VALUES) + 1 and "best" in table


def test_tune_accepts_a_loaded_scenario_and_the_report_steering_weight():
    scn = load_scenario("open-field")
    res = tune(scn, "steering_weight", [2, 15], method="steering-lattice")
    assert res.best_value in (2, 15)
    assert all(r.outcome == "reached" for r in res.rows)


def test_tune_bad_input():
    with pytest.raises(InvalidParameter, match="--values: must not be empty"):
        tune("seed-field", "turn_penalty", [])
    with pytest.raises(InvalidParameter, match="unknown parameter 'wobble'"):
        tune("seed-field", "wobble", [1])
    with pytest.raises(InvalidParameter, match="--values"):
        tune("seed-field", "turn_penalty", [-1.0])
    with pytest.raises(ScenarioError, match="no-such"):
        tune("no-such", "turn_penalty", [1.0])
    assert parse_values("1, 2.5,auto") == [1, 2.5, "auto"]


def _parse(argv):
    p = argparse.ArgumentParser()
    add_sweep_parsers(p.add_subparsers(dest="command"), argparse.ArgumentParser)
    return p.parse_args(argv)


def test_cli_sweep_prints_the_table_and_writes_files(tmp_path, capsys):
    out = tmp_path / "m"
    assert (
        cmd_sweep(
            _parse(["sweep", "report-methods", "--quick", "--workers", "1", "--out", str(out)])
        )
        == 0
    )
    text = capsys.readouterr().out
    for m in ("astar", "theta-star", "field-dstar", "steering-lattice", "hybrid-astar"):
        assert f"| {m} |" in text
    assert (out / "results.csv").is_file() and (out / "summary.md").is_file()
    assert (out / "time_ms.png").stat().st_size > 0 and (out / "length_m.png").stat().st_size > 0


def test_cli_tune_and_bad_scheduler(tmp_path, capsys):
    assert (
        cmd_tune(_parse(["tune", "open-field", "--param", "turn_penalty", "--values", "0.5,4"]))
        == 0
    )
    assert "best turn_penalty =" in capsys.readouterr().out
    pytest.importorskip("dask.distributed")
    with pytest.raises(InvalidParameter, match=r"tcp://127\.0\.0\.1:9"):
        cmd_sweep(
            _parse(
                [
                    "sweep",
                    "report-delta",
                    "--quick",
                    "--scheduler",
                    "tcp://127.0.0.1:9",
                    "--connect-timeout",
                    "1",
                    "--out",
                    str(tmp_path / "d"),
                ]
            )
        )
