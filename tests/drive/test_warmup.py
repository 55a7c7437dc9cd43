"""The kernel warm-up: what it runs, when it announces itself, and that drives never time compilation."""

from __future__ import annotations

import io
import json
import subprocess
import sys

import pytest

from reference import subprocess_env
from terrapath import cli
from terrapath.drive import warmup as W
from terrapath.errors import InvalidParameter
from terrapath.search import warmup as SW


def test_warm_up_runs_each_step_once_per_process():
    first = W.warm_up(["astar", "theta-star"], drive=False)
    assert first.problems == ()
    again = W.warm_up(["astar", "theta-star"], drive=False)
    assert again.steps == () and again.skipped == ("plan astar", "plan theta-star")
    assert {"plan astar", "plan theta-star"} <= {s.name for s in W.warmup_history().steps}


def test_warm_up_plans_the_steps_a_drive_needs():
    steps = [
        name for _key, name, _run, _mods in W._plan_steps(["astar-smooth"], True, None, None, None)
    ]
    assert steps == ["plan astar-smooth", "incremental astar", "drive astar-smooth/incremental"]
    lattice = W._plan_steps(
        ["steering-lattice", "astar"], ["steering-lattice"], ["full"], None, None
    )
    assert [s[1] for s in lattice] == [
        "plan steering-lattice",
        "plan astar",
        "drive steering-lattice/full",
    ]


def test_warm_up_rejects_unknown_names():
    with pytest.raises(InvalidParameter, match="method"):
        W.warm_up(["a-star"])
    with pytest.raises(InvalidParameter, match=r"replanners: .*'fast'"):
        W.warm_up(["astar"], replanners=["fast"])
    with pytest.raises(InvalidParameter, match="drive: 'field-dstar' is not among"):
        W.warm_up(["astar"], drive=["field-dstar"])


def test_tiny_drive_of_each_method_replans_and_reaches():
    """The warm-up's own drive exercises a re-plan for the point and the car-like methods."""
    for method, replanner in (("astar", "incremental"), ("hybrid-astar", "full")):
        assert W._tiny_drive(method, replanner, None) == []


def test_kernels_of_follows_imports_and_whole_modules():
    import terrapath.motion.primitives  # noqa: F401

    names = SW.kernels_of(["terrapath.motion.primitives"])
    assert "curves.*" in names  # imported as a module: any of its kernels may run
    assert any(n.startswith("footprint.") for n in names)
    assert SW.cold_kernels(["no.such_kernel"]) == ()


def _forced_cold(monkeypatch):
    """Make the next warm-up of a step think a kernel is cold (the steps still run, warm)."""
    monkeypatch.setattr(W, "_DONE", set())
    monkeypatch.setattr(W, "_cold", lambda steps: ("astar.astar_search",))


def test_progress_is_reported_only_when_something_compiles(monkeypatch):
    seen: list[W.WarmupProgress] = []
    W.warm_up(["astar"], drive=False)
    with W.report_progress(seen.append):
        W.warm_up(["astar"], drive=False)  # done already: nothing to report
        monkeypatch.setattr(W, "_DONE", set())
        W.warm_up(["astar"], drive=False)  # runs again, but every kernel is cached
    assert seen == []
    _forced_cold(monkeypatch)
    with W.report_progress(seen.append):
        W.warm_up(["astar"], drive=False)
    assert [(p.step, p.done, p.total) for p in seen] == [("plan astar", 0, 1), ("", 1, 1)]
    assert seen[0].cold == ("astar.astar_search",)


class _Terminal(io.StringIO):
    def isatty(self) -> bool:
        return True


def test_compile_notice_only_on_a_terminal(monkeypatch, capsys):
    real_cold = W._cold
    _forced_cold(monkeypatch)
    with cli._compile_notice():  # stderr captured by pytest: not a terminal
        W.warm_up(["astar"], drive=False)
    assert capsys.readouterr().err == ""

    _forced_cold(monkeypatch)
    term = _Terminal()
    monkeypatch.setattr(sys, "stderr", term)
    with cli._compile_notice():
        W.warm_up(["astar"], drive=False)
    assert "compiling kernels (first run only)" in term.getvalue()

    monkeypatch.setattr(W, "_cold", real_cold)  # really warm: a terminal shows nothing either
    monkeypatch.setattr(W, "_DONE", set())
    term = _Terminal()
    monkeypatch.setattr(sys, "stderr", term)
    with cli._compile_notice():
        W.warm_up(["astar"], drive=False)
    assert term.getvalue() == ""


_COLD_DRIVE = """
import json
import terrapath as tp
from terrapath.drive.warmup import pending_kernels, warmup_history
cold = pending_kernels(["astar"], replanners=["incremental"])
log = tp.drive("seed-field-hidden", "incremental", 0, max_time_s=25.0)
initial = [e for e in log.events if e["kind"] == "initial-plan"][0]
hist = warmup_history()
after = pending_kernels(["astar"], replanners=["incremental"])
print(json.dumps({
    "cold": list(cold), "after": list(after), "outcome": log.outcome,
    "latencies": [r.elapsed_s for r in log.replans], "initial_s": initial["elapsed_s"],
    "steps": [s.name for s in hist.steps], "compiled": list(hist.compiled),
    "warmup_s": hist.elapsed_s, "problems": list(hist.problems),
}))
"""


@pytest.mark.slow
def test_first_drive_on_an_empty_cache_times_no_compilation(tmp_path):
    """A fresh numba cache: ``tp.drive`` compiles before its clock starts, so every measured
    re-plan latency (threaded, measured model) is far below the compile time."""
    env = subprocess_env(NUMBA_CACHE_DIR=str(tmp_path / "numba-cache"))
    proc = subprocess.run(
        [sys.executable, "-c", _COLD_DRIVE],
        env=env,
        capture_output=True,
        text=True,
        timeout=900,
    )
    assert proc.returncode == 0, proc.stderr[-3000:]
    out = json.loads(proc.stdout.strip().splitlines()[-1])
    assert out["cold"], "the cache was not empty"
    assert out["after"] == []  # every kernel the notice looks at was compiled by the warm-up
    assert out["steps"] == ["plan astar", "incremental astar", "drive astar/incremental"]
    assert out["problems"] == []
    assert any(k.startswith("dstar_lite.") for k in out["compiled"])
    assert any(k.startswith("astar.") for k in out["compiled"])
    assert any(k.startswith("footprint.") for k in out["compiled"])
    assert out["warmup_s"] > 2.0  # it did compile...
    assert out["latencies"], out["outcome"]
    assert max(out["latencies"]) < 0.5 and out["initial_s"] < 0.5  # ...and no re-plan did


def test_warm_up_imports_no_matplotlib():
    code = (
        "import sys\n"
        "from terrapath.drive.warmup import warm_up\n"
        "rep = warm_up(['astar'])\n"
        "assert not rep.problems, rep.problems\n"
        "assert 'matplotlib' not in sys.modules\n"
    )
    proc = subprocess.run(
        [sys.executable, "-c", code], env=subprocess_env(), capture_output=True, text=True
    )
    assert proc.returncode == 0, proc.stderr[-2000:]
