"""Sweep throughput: the local pool with 2 workers vs 1 on report-methods, and per-run overhead.

Usage::

    python benchmarks/bench_sweep.py [--repeat 3] [--runs 3]

Throughput is runs per second of *warm* execution (``SweepResult.run_wall_s``: from the moment
every worker is warm to the last row), measured for 1 and 2 workers back to back within one
repeat so that load from other processes affects both alike; the ratio is reported per repeat and
as the median. Per-run overhead is, with one worker, the wall time per run minus the time spent
planning inside the run (``plan_total_s``: the warm-up plan plus the timed plans), i.e. scenario
building (cached per worker), metrics, pickling and the journal's fsync.
"""

from __future__ import annotations

import argparse
import statistics
import tempfile
from pathlib import Path

from terrapath.experiments import load_spec, run_sweep
from terrapath.experiments.spec import spec_from_dict


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument(
        "--runs", type=int, default=10, help="timed plans per run (the spec's measure.runs)"
    )
    args = ap.parse_args()
    base = load_spec("report-methods")
    from importlib import resources

    import yaml

    data = yaml.safe_load(
        resources.files("terrapath.experiments")
        .joinpath("specs", "report-methods.yaml")
        .read_text()
    )
    data["measure"]["runs"] = args.runs
    spec = spec_from_dict(data, source="report-methods")
    print(
        f"report-methods: {spec.n_runs} runs ({len(base.methods)} methods x {len(base.scenarios)} maps), "
        f"{args.runs} timed plans each"
    )
    ratios, overheads = [], []
    with tempfile.TemporaryDirectory() as tmp:
        for rep in range(args.repeat):
            res = {}
            for w in (1, 2):
                res[w] = run_sweep(spec, Path(tmp) / f"r{rep}-w{w}", workers=w, progress=False)
                assert not res[w].errors, res[w].errors
            r1, r2 = res[1], res[2]
            ratio = r2.throughput_per_s / r1.throughput_per_s
            plan = sum(r["plan_total_s"] for r in r1.rows) / len(r1.rows)
            per_run = r1.run_wall_s / len(r1.rows)
            overhead_ms = (per_run - plan) * 1e3
            ratios.append(ratio)
            overheads.append(overhead_ms)
            print(
                f"repeat {rep}: 1 worker {r1.throughput_per_s:6.1f} runs/s, 2 workers {r2.throughput_per_s:6.1f} "
                f"runs/s, ratio {ratio:.2f}x; per run {per_run * 1e3:.1f} ms of which planning {plan * 1e3:.1f} ms "
                f"-> overhead {overhead_ms:.1f} ms"
            )
    print(
        f"median: ratio {statistics.median(ratios):.2f}x (goal >= 1.7x), "
        f"overhead {statistics.median(overheads):.1f} ms per run (goal < 50 ms)"
    )


if __name__ == "__main__":
    main()
