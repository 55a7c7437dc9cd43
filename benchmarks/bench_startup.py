"""Start-up: ``terrapath plan seed-field`` in a new process, and the first ``terrapath demo``.

Two rows of issue 15, each against its goal:

* warm (default): ``terrapath plan seed-field --out path.geojson`` in a new process with the
  kernel cache warm (one untimed run first), median of ``--runs``; goal <= 0.5 s. Printed beside
  it, measured alternately in the same loop: the *floor*, a new process that only imports numpy,
  numba and scipy.ndimage and calls one cached numba kernel (numba's own import and runtime set-up,
  which every terrapath command pays), and the CPU seconds of both, which a loaded machine
  inflates less than the wall time.
* ``--first-run``: ``terrapath demo`` with an empty kernel cache (``NUMBA_CACHE_DIR`` a new
  folder, as after ``pip install .``): seconds from the process start to the "first path" line
  (to the first line of output for a demo without one) and to the end; goal <= 30 s to the first
  path on a quiet machine.

The load average is printed: the figures are only comparable on a machine equally loaded.

Usage: ``python benchmarks/bench_startup.py [--runs 7] [--first-run]``
"""

from __future__ import annotations

import argparse
import os
import resource
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

GOAL_WARM_S = 0.5
GOAL_FIRST_PATH_S = 30.0

FLOOR = """
import numpy as np, numba, scipy.ndimage
@numba.njit(cache=True)
def f(a):
    s = 0.0
    for x in a:
        s += x
    return s
f(np.ones(3))
"""


def _terrapath() -> list[str]:
    """The ``terrapath`` command of this interpreter (its console script, else ``-m``)."""
    exe = Path(sys.executable).with_name("terrapath")
    if exe.exists() and not os.environ.get("PYTHONPATH"):
        return [str(exe)]
    found = shutil.which("terrapath")
    if found and not os.environ.get("PYTHONPATH"):
        return [found]
    return [sys.executable, "-m", "terrapath"]


def _timed(cmd: list[str], env: dict[str, str] | None = None) -> tuple[float, float]:
    """Wall and CPU (user + system) seconds of one run of ``cmd``."""
    r0 = resource.getrusage(resource.RUSAGE_CHILDREN)
    t = time.perf_counter()
    subprocess.run(cmd, check=True, capture_output=True, env=env)
    wall = time.perf_counter() - t
    r1 = resource.getrusage(resource.RUSAGE_CHILDREN)
    return wall, (r1.ru_utime - r0.ru_utime) + (r1.ru_stime - r0.ru_stime)


def _load() -> str:
    return (
        "load average "
        + " / ".join(f"{x:.1f}" for x in os.getloadavg())
        + f" on {os.cpu_count()} CPUs"
    )


def warm(runs: int) -> None:
    with tempfile.TemporaryDirectory() as tmp:
        floor_py = Path(tmp) / "floor.py"
        floor_py.write_text(FLOOR, encoding="utf-8")
        plan = [*_terrapath(), "plan", "seed-field", "--out", str(Path(tmp) / "path.geojson")]
        floor = [sys.executable, str(floor_py)]
        for cmd in (plan, floor):  # compile or load once, untimed
            subprocess.run(cmd, check=True, capture_output=True)
        times: dict[str, list[tuple[float, float]]] = {"plan": [], "floor": []}
        for _ in range(runs):  # alternately, so that both see the same load
            times["plan"].append(_timed(plan))
            times["floor"].append(_timed(floor))
    wall = {k: statistics.median(w for w, _ in v) for k, v in times.items()}
    cpu = {k: statistics.median(c for _, c in v) for k, v in times.items()}
    verdict = "meets" if wall["plan"] <= GOAL_WARM_S else "misses"
    print(
        f"terrapath plan seed-field --out path.geojson (new process, kernels cached): "
        f"median {wall['plan']:.2f} s wall, {cpu['plan']:.2f} s CPU, min "
        f"{min(w for w, _ in times['plan']):.2f} s over {runs} runs; goal <= {GOAL_WARM_S} s: {verdict}"
    )
    print(
        f"floor (numpy + numba + scipy.ndimage + one cached kernel): median {wall['floor']:.2f} s "
        f"wall, {cpu['floor']:.2f} s CPU; terrapath's own share {wall['plan'] - wall['floor']:.2f} s "
        f"wall, {cpu['plan'] - cpu['floor']:.2f} s CPU"
    )
    print(_load())


def first_run() -> None:
    with tempfile.TemporaryDirectory() as tmp:
        env = dict(os.environ, NUMBA_CACHE_DIR=str(Path(tmp) / "numba-cache"))
        cmd = [*_terrapath(), "demo", "--out", str(Path(tmp) / "demo")]
        t0 = time.perf_counter()
        first: float | None = None
        first_line = ""
        with subprocess.Popen(
            cmd, stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, text=True, env=env
        ) as proc:
            assert proc.stdout is not None
            for line in proc.stdout:
                if first is None and line.strip():
                    first, first_line = time.perf_counter() - t0, line.strip()
        total = time.perf_counter() - t0
        if proc.returncode != 0:
            raise SystemExit(f"terrapath demo failed (exit {proc.returncode})")
    shown = first_line if len(first_line) < 100 else first_line[:97] + "..."
    verdict = "meets" if first is not None and first <= GOAL_FIRST_PATH_S else "misses"
    print(
        f"terrapath demo, empty kernel cache: first output after {first if first is not None else float('nan'):.1f} s "
        f"({shown!r}); done after {total:.1f} s; goal <= {GOAL_FIRST_PATH_S:.0f} s to the first "
        f"path on a quiet machine: {verdict} here"
    )
    print(_load())


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=7)
    ap.add_argument(
        "--first-run", action="store_true", help="time terrapath demo with an empty kernel cache"
    )
    args = ap.parse_args()
    if args.first_run:
        first_run()
    else:
        warm(args.runs)


if __name__ == "__main__":
    main()
