"""On-line drive benchmarks: simulation speed and re-plan latency on seed-field.

* Simulation speed: drives of ``seed-field`` (no unknown obstacles) and ``seed-field-hidden``
  (hidden obstacles, a moving animal, obstacle roulette) with the default threaded re-planning
  and measured latency, animation excluded; the figure is the wall time per 60 s of simulated
  driving (target < 1.2 s, i.e. >= 50x real time).
* Re-plan latency per method and re-planner: every re-plan of ``--drives`` seeded drives of
  ``seed-field-hidden`` (with its animal) with roulette (probability 1/100 per 0.1 s step), for
  every method and every re-planner that drives it (the registry's ``Method.replanners``),
  threaded with measured latency: median and worst measured wall time of a re-plan
  (``ReplanRecord.elapsed_s``) and the median drive time, next to the on-line goal -- worst
  re-plan <= 50 ms for the grid methods, <= 500 ms for the car-like ones (the registry's
  ``takes_heading``) -- and the ratio worst / goal (<= 1 meets it). The report: 19 ms A*,
  50 ms Field D* in MATLAB on a 2012 laptop.

Numba kernels are compiled (or loaded from the cache) by a short warm-up drive of every
combination first.

Usage::

    python benchmarks/bench_drive.py [--drives N] [--methods astar,field-dstar]
        [--replanners local,full] [--skip-speed]
"""

from __future__ import annotations

import argparse
import platform
import statistics
import time

import numpy as np

from terrapath.drive.options import REPLANNERS
from terrapath.drive.simulator import drive
from terrapath.scenarios import load_scenario
from terrapath.search.registry import METHODS, get_method

#: The issue's on-line goal for the worst re-plan on seed-field-hidden, seconds.
WORST_REPLAN_GOAL_S = {"grid": 0.050, "car-like": 0.500}


def _names(text: str | None, choices: list[str], what: str) -> list[str]:
    """A comma-separated list of choices (all of them when ``text`` is None)."""
    if text is None:
        return list(choices)
    names = [n.strip() for n in text.split(",") if n.strip()]
    bad = [n for n in names if n not in choices]
    if bad or not names:
        raise SystemExit(f"--{what}: expected some of {', '.join(choices)}, got {text!r}")
    return names


def combinations(methods: list[str], replanners: list[str]) -> list[tuple[str, str]]:
    """(method, re-planner) pairs of the filters that the registry says can be driven."""
    return [(m, rp) for m in methods for rp in replanners if rp in get_method(m).replanners]


def latency_table(scenario, pairs: list[tuple[str, str]], drives: int) -> None:
    """Print median / worst re-plan latency and drive time per (method, re-planner)."""
    print(
        f"\n## Re-plan latency per method ({drives} seeded drives each of seed-field-hidden with "
        "its animal, roulette 1/100 per step, threaded, measured latency)\n"
    )
    print(
        "| method | re-planner | kind | reached | re-plans | median ms | worst ms | goal ms | "
        "worst / goal | median drive s | collisions |"
    )
    print("|---|---|---|---:|---:|---:|---:|---:|---:|---:|---:|")
    for method, rp in pairs:
        el: list[float] = []
        times, reached, coll = [], 0, 0
        for seed in range(drives):
            log = drive(
                scenario,
                replanner=rp,
                seed=seed,
                roulette={"chance": 100},
                replan={"method": method},
            )
            el += [r.elapsed_s for r in log.replans]
            times.append(log.drive_time_s)
            reached += log.reached
            coll += log.collisions
        kind = "car-like" if get_method(method).takes_heading else "grid"
        goal_ms = WORST_REPLAN_GOAL_S[kind] * 1e3
        ms = np.array(el) * 1e3
        med = f"{statistics.median(ms):.2f}" if len(ms) else "-"
        worst = f"{ms.max():.2f}" if len(ms) else "-"
        ratio = f"{ms.max() / goal_ms:.2f}" if len(ms) else "-"
        print(
            f"| {method} | {rp} | {kind} | {reached}/{drives} | {len(ms)} | {med} | {worst} | "
            f"{goal_ms:.0f} | {ratio} | {statistics.median(times):.1f} | {coll} |"
        )


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument(
        "--drives",
        type=int,
        default=20,
        help="seeded drives per method and re-planner for the latency table",
    )
    ap.add_argument("--methods", help="comma-separated methods (default: every method)")
    ap.add_argument(
        "--replanners", help="comma-separated re-planners (default: every one a method supports)"
    )
    ap.add_argument(
        "--skip-speed", action="store_true", help="leave out the simulation-speed table"
    )
    args = ap.parse_args()
    methods = _names(args.methods, list(METHODS), "methods")
    pairs = combinations(methods, _names(args.replanners, list(REPLANNERS), "replanners"))
    if not pairs:
        raise SystemExit("no method of --methods supports a re-planner of --replanners")
    plain = load_scenario("seed-field")
    hidden = load_scenario("seed-field-hidden")
    for method, rp in pairs:  # warm-up: compile the kernels
        drive(hidden, replanner=rp, threaded=False, max_time_s=20.0, replan={"method": method})

    print(
        f"# terrapath drive benchmark ({platform.processor() or platform.machine()}, Python {platform.python_version()})\n"
    )
    if not args.skip_speed:
        speed_table(plain, hidden)
    latency_table(hidden, pairs, args.drives)


def speed_table(plain, hidden) -> None:
    """Print wall time per simulated minute of the scenario's own method, per re-planner."""
    print("## Simulation speed (threaded, measured latency)\n")
    print(
        "| scenario | re-planner | outcome | simulated s | wall s | wall per 60 s simulated | x real time |"
    )
    print("|---|---|---|---:|---:|---:|---:|")
    for name, scn, kw in (
        ("seed-field", plain, {}),
        ("seed-field-hidden", hidden, {}),
        ("seed-field-hidden + roulette", hidden, {"roulette": {"chance": 100}}),
    ):
        for rp in ("local", "full", "incremental"):
            best = None
            for _ in range(3):
                t0 = time.perf_counter()
                log = drive(scn, replanner=rp, seed=1, **kw)
                wall = time.perf_counter() - t0
                best = wall if best is None else min(best, wall)
            assert best is not None
            per60 = best * 60.0 / log.drive_time_s
            print(
                f"| {name} | {rp} | {log.outcome} | {log.drive_time_s:.1f} | {best:.3f} | {per60:.3f} | "
                f"{log.drive_time_s / best:.0f} |"
            )


if __name__ == "__main__":
    main()
