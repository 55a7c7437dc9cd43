"""Declared options (terrapath.config.option) and structured errors (TerrapathError.within)."""

from __future__ import annotations

import dataclasses
import pickle

import pytest

from terrapath.cli import main
from terrapath.config import describe_options, spec_of
from terrapath.drive.options import OPTION_GROUPS, DriveOptions, validate_drive_section
from terrapath.errors import InvalidParameter, ScenarioError
from terrapath.search.registry import available_methods, get_method


def _option_classes() -> list[type]:
    from terrapath.maps.costmap import InflationOptions
    from terrapath.maps.obstacles import FieldOptions
    from terrapath.motion.vehicle import Vehicle

    methods = [get_method(m).options_class() for m in available_methods()]
    return [
        *methods,
        *OPTION_GROUPS.values(),
        DriveOptions,
        Vehicle,
        FieldOptions,
        InflationOptions,
    ]


@pytest.mark.parametrize("cls", _option_classes(), ids=lambda c: c.__name__)
def test_every_field_is_declared_and_described(cls):
    fields = [f for f in dataclasses.fields(cls) if f.init]
    assert all(spec_of(f) is not None for f in fields), cls
    rows = describe_options(cls)
    assert [r.name for r in rows] == [f.name for f in fields]
    assert all(r.doc for r in rows), [r.name for r in rows if not r.doc]


def test_structured_error_is_rerooted_not_rewritten():
    with pytest.raises(InvalidParameter) as info:
        validate_drive_section({"sensor": {"range_m": -3}})
    err = info.value
    assert err.path == ("drive", "sensor", "range_m") and err.value == -3
    assert err.expected == "> 0" and str(err) == "drive.sensor.range_m: must be > 0, got -3"
    moved = err.within("params", 0).recast(ScenarioError, source="bad.yaml")
    assert isinstance(moved, ScenarioError) and moved.path[:2] == ("params", 0)
    assert str(moved) == "bad.yaml: params[0].drive.sensor.range_m: must be > 0, got -3"
    again = pickle.loads(pickle.dumps(moved))
    assert str(again) == str(moved) and again.path == moved.path


def test_message_only_errors_keep_working():
    err = InvalidParameter("no map given")
    assert str(err) == "no map given" and err.path == ()
    assert str(err.within("scenarios", 2)) == "scenarios[2]: no map given"


def test_cli_lists_a_methods_options(capsys):
    assert main(["options", "astar"]) == 0
    out = capsys.readouterr().out
    assert "heuristic_weight" in out and ">= 1.0" in out and "one of auto, always, never" in out
    assert main(["options", "no-such-method"]) == 2
