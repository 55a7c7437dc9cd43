"""Wall time of ``terrapath plan seed-field`` in a new process, with the kernel cache warm.

The goal: under 2 s for the second run (import + load + plan + write). The first run may
compile the kernels (or load them from the on-disk cache); the next runs are timed.

Usage: ``python benchmarks/bench_startup.py [--runs 5]``
"""

from __future__ import annotations

import argparse
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=5)
    args = ap.parse_args()
    exe = shutil.which("terrapath")
    cmd = [exe] if exe else [sys.executable, "-m", "terrapath.cli"]
    with tempfile.TemporaryDirectory() as tmp:
        out = str(Path(tmp) / "path.geojson")
        full = [*cmd, "plan", "seed-field", "--out", out]
        subprocess.run(full, check=True, capture_output=True)
        times = []
        for _ in range(args.runs):
            t = time.perf_counter()
            subprocess.run(full, check=True, capture_output=True)
            times.append(time.perf_counter() - t)
    print(
        f"terrapath plan seed-field --out path.geojson: median {statistics.median(times):.2f} s, "
        f"min {min(times):.2f} s over {args.runs} runs (goal < 2 s)"
    )


if __name__ == "__main__":
    main()
