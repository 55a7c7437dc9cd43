"""On-line drive benchmarks: simulation speed and re-plan latency on seed-field.

* Simulation speed: drives of ``seed-field`` (no unknown obstacles) and ``seed-field-hidden``
  (hidden obstacles, a moving animal, obstacle roulette) with the default threaded re-planning
  and measured latency, animation excluded; the figure is the wall time per 60 s of simulated
  driving (target < 1.2 s, i.e. >= 50x real time).
* Re-plan latency: every re-plan of ``--drives`` seeded drives of ``seed-field-hidden`` (the
  animal left out) with roulette (probability 1/100 per 0.1 s step), per re-planner; median and
  90th percentile of the measured wall time of each re-plan (target: median < 2 ms; the report:
  19 ms A*, 50 ms Field D* in MATLAB on a 2012 laptop).

Numba kernels are compiled (or loaded from the cache) by a warm-up drive first.

Usage::

    python benchmarks/bench_drive.py [--drives N]
"""

from __future__ import annotations

import argparse
import dataclasses
import platform
import statistics
import time

import numpy as np

from terrapath.drive.simulator import drive
from terrapath.scenarios import load_scenario


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument(
        "--drives", type=int, default=20, help="seeded drives per re-planner for the latency table"
    )
    args = ap.parse_args()
    plain = load_scenario("seed-field")
    hidden = load_scenario("seed-field-hidden")
    still = dataclasses.replace(hidden, moving_obstacles=())
    for rp in ("local", "full", "incremental"):  # warm-up: compile the kernels
        drive(hidden, replanner=rp, threaded=False, max_time_s=20.0)

    print(
        f"# terrapath drive benchmark ({platform.processor() or platform.machine()}, Python {platform.python_version()})\n"
    )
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

    print(f"\n## Re-plan latency ({args.drives} seeded drives each, roulette 1/100 per step)\n")
    print("| re-planner | drives reached | re-plans | median ms | p90 ms | max ms | collisions |")
    print("|---|---:|---:|---:|---:|---:|---:|")
    for rp in ("local", "full", "incremental"):
        el, reached, coll = [], 0, 0
        for seed in range(args.drives):
            log = drive(still, replanner=rp, seed=seed, threaded=False, roulette={"chance": 100})
            el += [r.elapsed_s for r in log.replans]
            reached += log.reached
            coll += log.collisions
        ms = np.array(el) * 1e3
        print(
            f"| {rp} | {reached}/{args.drives} | {len(ms)} | {statistics.median(ms):.3f} | "
            f"{np.percentile(ms, 90):.3f} | {ms.max():.2f} | {coll} |"
        )


if __name__ == "__main__":
    main()
