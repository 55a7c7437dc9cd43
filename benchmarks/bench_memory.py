"""Peak memory of one A* query on a large map, measured in a fresh process.

The goal: a 4000 x 4000 map plans with a peak RSS under 1 GB. The map is random terrain
(cost 1-3 per metre) with about 10 % lethal cells in blobs, start and goal in opposite corners.

Usage: ``python benchmarks/bench_memory.py [--size 4000] [--method astar]``
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys

CHILD = r"""
import json, resource, sys, time
import numpy as np
from scipy import ndimage
import terrapath as tp

n, method = int(sys.argv[1]), sys.argv[2]
rng = np.random.default_rng(1)
cost = rng.uniform(1.0, 3.0, (n, n))
blobs = ndimage.gaussian_filter(rng.standard_normal((n, n)), 4.0)
cost[blobs > np.quantile(blobs, 0.90)] = np.inf
cost[:8, :8] = 1.0
cost[-8:, -8:] = 1.0
grid = tp.GridMap(cost)
del cost, blobs
t = time.perf_counter()
res = tp.plan(grid, (2.5, 2.5), (n - 2.5, n - 2.5), method=method)
elapsed = time.perf_counter() - t
print(json.dumps({"size": n, "method": method, "status": res.status.value, "plan_s": elapsed,
                  "peak_rss_mb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0}))
"""


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--size", type=int, default=4000)
    ap.add_argument("--method", default="astar")
    args = ap.parse_args()
    out = subprocess.run(
        [sys.executable, "-c", CHILD, str(args.size), args.method],
        capture_output=True,
        text=True,
        check=True,
    ).stdout
    r = json.loads(out.strip().splitlines()[-1])
    verdict = "OK" if r["peak_rss_mb"] < 1024 else "OVER 1 GB"
    print(
        f"{r['method']} on {r['size']} x {r['size']}: {r['status']}, {r['plan_s']:.2f} s, "
        f"peak RSS {r['peak_rss_mb']:.0f} MB ({verdict})"
    )


if __name__ == "__main__":
    main()
