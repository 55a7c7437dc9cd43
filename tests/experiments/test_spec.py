"""Sweep specs: the built-in report studies load; bad specs fail before anything runs, naming the
YAML path; random report-like fields are reproducible, free at start and goal, and connected."""

from __future__ import annotations

import numpy as np
import pytest
import yaml
from scipy import ndimage

from terrapath.errors import InvalidParameter, ScenarioError
from terrapath.experiments.runner import run_sweep
from terrapath.experiments.spec import BUILTIN_SPECS, load_spec, random_field_dicts, spec_from_dict
from terrapath.experiments.sweep import expand
from terrapath.scenarios import scenario_from_dict
from terrapath.search.planner import METHODS

BASE = {
    "scenarios": ["open-field"],
    "methods": ["astar"],
    "params": {"heuristic_weight": {"values": [1, 2]}},
}


def _spec(**changes):
    data = {**BASE, **changes}
    return spec_from_dict(data, source="bad.yaml")


@pytest.mark.parametrize("name", BUILTIN_SPECS)
def test_builtin_specs_load_full_and_reduced(name):
    full = load_spec(name)
    quick = load_spec(name, reduced=True)
    assert full.name == name
    assert 0 < quick.n_runs < full.n_runs
    assert len(expand(quick)) == quick.n_runs


def test_report_methods_has_every_registered_method_and_astar_baseline():
    spec = load_spec("report-methods")
    assert spec.methods == tuple(METHODS)
    assert spec.baseline == "astar"
    assert len(spec.scenarios) == 5  # the report's five workspace configurations


def test_report_study_ranges_follow_the_report():
    hw = dict(load_spec("report-heuristic-weight").params)["heuristic_weight"]
    assert hw[0] == 1 and max(hw) == 30 and 20 in hw
    sw = load_spec("report-steering-weight")
    assert sw.drive and {1, 5, 10, 15, 1000} <= set(dict(sw.params)["steering_weight"])
    assert 6 in dict(load_spec("report-delta").params)["delta"]
    assert 1.0 in dict(load_spec("report-node-size").params)["resolution_m"]


@pytest.mark.parametrize(
    ("changes", "path", "text"),
    [
        (
            {"params": {"heuristic_weight": {"values": []}}},
            "params.heuristic_weight.values",
            "must not be empty",
        ),
        (
            {"params": {"heuristic_wieght": {"values": [1]}}},
            "params.heuristic_wieght",
            "unknown parameter",
        ),
        ({"methods": ["astar", "a-star"]}, "methods[1]", "unknown method 'a-star'"),
        (
            {"scenarios": ["open-field", "no-such-field"]},
            "scenarios[1]",
            "unknown scenario 'no-such-field'",
        ),
        (
            {"measure": {"repeats": 3}},
            "measure.repeats",
            "unknown key; expected one of runs, drive",
        ),
        ({"colour": "red"}, "colour", "unknown key"),
        (
            {"params": {"heuristic_weight": {"values": [1, -2]}}},
            "params.heuristic_weight.values[1]",
            "heuristic_weight",
        ),
        ({"params": {"delta": {"values": [4]}}}, "params.delta", "unknown parameter 'delta'"),
        (
            {"methods": ["steering-lattice", "astar"], "params": {"delta": [4]}},
            "params.delta",
            "method 'astar'",
        ),
        ({"params": {"resolution_m": [0.0]}}, "params.resolution_m[0]", "must be > 0"),
        ({"params": {"replanner": ["sideways"]}}, "params.replanner[0]", "replanner"),
        ({"fixed": {"max_steer_deg": 95.0}}, "fixed.max_steer_deg[0]", "< 90"),
        ({"seeds": []}, "seeds", "must not be empty"),
    ],
)
def test_bad_spec_names_the_yaml_path(changes, path, text):
    with pytest.raises(ScenarioError) as exc:
        _spec(**changes)
    msg = str(exc.value)
    assert msg.startswith("bad.yaml: "), msg
    assert f" {path}: " in msg or f" {path}" in msg, msg
    assert text in msg, msg


def test_bad_spec_file_fails_before_anything_runs(tmp_path):
    spec = tmp_path / "bad.yaml"
    spec.write_text(yaml.safe_dump({**BASE, "params": {"heuristic_weight": {"values": []}}}))
    out = tmp_path / "out"
    with pytest.raises(ScenarioError, match=r"params\.heuristic_weight\.values: must not be empty"):
        run_sweep(spec, out, workers=1)
    assert not out.exists()


def test_unknown_spec_name_lists_builtins():
    with pytest.raises(ScenarioError, match="report-methods"):
        load_spec("report-nothing")


def test_bad_workers_and_scheduler_values():
    spec = _spec()
    with pytest.raises(InvalidParameter, match="--workers"):
        run_sweep(spec, "unused", workers=0)
    with pytest.raises(InvalidParameter, match="--scheduler"):
        run_sweep(spec, "unused", scheduler=" ")


def test_aliases_and_kinds_expand_to_the_right_options():
    spec = spec_from_dict(
        {
            "scenarios": ["open-field"],
            "methods": ["steering-lattice"],
            "params": {"steering_weight": [15], "resolution_m": [1.0], "replanner": ["local"]},
        }
    )
    assert spec.drive  # a drive parameter turns driving on
    (run,) = expand(spec)
    from terrapath.experiments.spec import split_params

    parts = split_params(run.params, ["steering-lattice"])
    assert parts["planner"]["turn_penalty_per_rad"] == pytest.approx(
        180.0 / (np.pi * 15)
    )  # report eq. 9
    assert parts["map"] == {"resolution_m": 1.0}
    assert parts["drive"] == {"replanner": "local"}


def test_random_fields_reproducible_free_and_connected():
    a = random_field_dicts(3, 11)
    assert a == random_field_dicts(3, 11)
    assert a != random_field_dicts(3, 12)
    for data in a:
        assert len(data["obstacles"]) == 12
        assert {o["shape"] for o in data["obstacles"]} <= {
            "circle",
            "ellipse",
            "rectangle",
            "line",
            "point",
        }
        assert data["map"]["size_m"] == [100.0, 100.0]
        scn = scenario_from_dict(data)
        assert scn.start == (10.0, 10.0) and scn.goal == (90.0, 90.0)
        grid = scn.grid.inflate_for(scn.vehicle)
        labels, _ = ndimage.label(~grid.lethal)
        (sx, sy), (gx, gy) = grid.world_to_cell(*scn.start), grid.world_to_cell(*scn.goal)
        assert labels[sy, sx] != 0 and labels[sy, sx] == labels[gy, gx]


def test_random_maps_string_form_matches_mapping_form():
    s1 = spec_from_dict({**BASE, "scenarios": ["2 random maps from seed 5"]})
    s2 = spec_from_dict({**BASE, "scenarios": [{"random": {"count": 2, "seed": 5}}]})
    assert [s.label for s in s1.scenarios] == ["random-5-0", "random-5-1"]
    assert [s.data for s in s1.scenarios] == [s.data for s in s2.scenarios]


def test_run_ids_sort_in_grid_order_and_change_with_the_definition():
    runs = expand(_spec())
    assert [r.run_id for r in runs] == sorted(r.run_id for r in runs)
    other = expand(_spec(measure={"runs": 5}))
    assert {r.run_id for r in runs}.isdisjoint(r.run_id for r in other)
