"""Start-up: the plan command loads only what it calls; the demo's first path comes first."""

from __future__ import annotations

import json
import math
import subprocess
import sys

import pytest

import terrapath as tp
from reference import subprocess_env
from terrapath.drive import warmup as W
from terrapath.search.planner import plan_scenario

_PLAN_IMPORTS = """
import json, sys
from terrapath.cli import main
code = main(["plan", "seed-field", "--out", sys.argv[1]])
print(json.dumps({"code": code, "modules": sorted(sys.modules)}))
"""


def test_plan_in_a_new_process_imports_only_what_it_calls(tmp_path):
    out = tmp_path / "p.geojson"
    proc = subprocess.run(
        [sys.executable, "-c", _PLAN_IMPORTS, str(out)],
        env=subprocess_env(),
        capture_output=True,
        text=True,
    )
    assert proc.returncode == 0, proc.stderr[-2000:]
    got = json.loads(proc.stdout.strip().splitlines()[-1])
    assert got["code"] == 0 and out.stat().st_size > 0
    modules = set(got["modules"])
    for heavy in ("matplotlib", "tqdm", "rasterio", "pyproj", "PIL", "fastapi"):
        assert heavy not in modules, heavy
    # Only A*'s own kernels: no other planner's adapter or kernels, no drive simulator.
    for other in (
        "terrapath.search.hybrid_astar",
        "terrapath.search.theta_star",
        "terrapath.search.field_dstar",
        "terrapath.search.steering_lattice",
        "terrapath._core.hybrid_astar",
        "terrapath._core.theta_star",
        "terrapath._core.footprint",
        "terrapath.drive.simulator",
        "terrapath.viz",
        "terrapath.compare",
    ):
        assert other not in modules, other


def test_warm_first_runs_one_step_once_per_process():
    rep = W.warm_first("astar")
    assert rep.problems == ()
    again = W.warm_first("astar")
    assert again.steps == () and again.skipped == ("plan astar (first query)",)
    # The full warm-up of the method is a step of its own (its variants still run).
    assert "plan astar" not in W.warm_first("astar").skipped


def test_warm_first_reports_progress_when_cold(monkeypatch):
    seen: list[W.WarmupProgress] = []
    monkeypatch.setattr(W, "_DONE", set())
    monkeypatch.setattr(W, "_cold", lambda steps: ())
    with W.report_progress(seen.append):
        W.warm_first("astar")  # nothing cold: nothing to report
    assert seen == []
    monkeypatch.setattr(W, "_DONE", set())
    monkeypatch.setattr(W, "_cold", lambda steps: ("astar.astar_search",))
    with W.report_progress(seen.append):
        W.warm_first("astar", uniform=True)
    assert [(p.step, p.done, p.total) for p in seen] == [
        ("plan astar (first query)", 0, 1),
        ("", 1, 1),
    ]


def test_warm_first_rejects_an_unknown_method():
    with pytest.raises(tp.InvalidParameter, match="nope"):
        W.warm_first("nope")


class _Stop(Exception):
    pass


def test_demo_hands_over_its_first_path_before_the_other_kernels(monkeypatch, tmp_path):
    from terrapath.demo import run_demo

    events: list[str] = []
    firsts: list[tuple[object, float]] = []

    def first(res: object, after_s: float) -> None:
        events.append("first path")
        firsts.append((res, after_s))

    def full_warm_up(*args: object, **kwargs: object) -> None:
        events.append("warm_up")
        raise _Stop

    monkeypatch.setattr(W, "warm_up", full_warm_up)
    with pytest.raises(_Stop):
        run_demo(tmp_path / "demo", on_first_path=first)
    assert events == ["first path", "warm_up"]
    res, after_s = firsts[0]
    assert isinstance(res, tp.PlanResult) and res.reached_goal
    assert res.method == tp.load_scenario("seed-field").planner.method
    # The scenario's own plan: the same cost as planning it directly.
    again = plan_scenario(tp.load_scenario("seed-field"))
    assert math.isclose(res.cost, again.cost, rel_tol=1e-12)
    assert 0.0 < after_s < 600.0
