"""The ``terrapath sweep`` and ``terrapath tune`` subcommands (wired into ``terrapath.cli``).

``terrapath sweep report-methods`` prints the report's Table 5 analogue for every method;
``terrapath sweep spec.yaml --workers 2 --out results/`` runs a user spec in a local pool,
``--scheduler local`` on a Dask LocalCluster, ``--scheduler tcp://host:8786`` on a cluster.
``terrapath tune seed-field --param turn_penalty --values 0.5,1,2,4`` drives each value's plan
and keeps the fastest (the report's section 4.4.3).

Handlers return the exit code (0 ok); bad input raises a :class:`~terrapath.errors.TerrapathError`
that the main CLI prints as one line with exit code 2.
"""

from __future__ import annotations

import argparse
import math
from typing import Any

from ..errors import InvalidParameter

__all__ = ["add_sweep_parsers", "cmd_sweep", "cmd_tune"]


def add_sweep_parsers(subparsers: Any, parser_class: type | None = None) -> None:
    """Add ``sweep`` and ``tune`` to ``subparsers`` (from ``ArgumentParser.add_subparsers``).

    ``parser_class`` is the main CLI's parser class; the sub-parsers already inherit it from
    ``add_subparsers(parser_class=...)``, so it is accepted for the caller's clarity only.
    """
    from ..drive.options import REPLANNERS

    sw = subparsers.add_parser(
        "sweep", help="run a parameter sweep (a spec file or a built-in report study)"
    )
    sw.add_argument(
        "spec",
        metavar="SPEC",
        help="sweep spec YAML, or a built-in: report-node-size, report-heuristic-weight, "
        "report-delta, report-steering-weight, report-methods, fastest-path",
    )
    sw.add_argument(
        "--workers", type=int, metavar="N", help="worker processes (default: CPU count)"
    )
    sw.add_argument(
        "--scheduler",
        metavar="ADDRESS",
        help="run on Dask: 'local' for a LocalCluster, or a scheduler address (tcp://host:8786)",
    )
    sw.add_argument(
        "--out", metavar="DIR", help="output folder (default: sweep-<name>); re-running resumes"
    )
    sw.add_argument(
        "--quick", action="store_true", help="reduced sizes (the spec's quick: section)"
    )
    sw.add_argument("--no-plots", action="store_true", help="skip the PNG plots")
    sw.add_argument(
        "--connect-timeout",
        type=float,
        default=3.0,
        metavar="S",
        help="seconds to try to reach a --scheduler address (default 3)",
    )

    tu = subparsers.add_parser(
        "tune", help="choose a parameter by simulated drive time (report section 4.4.3)"
    )
    tu.add_argument("scenario", metavar="SCENARIO", help="built-in scenario name or scenario YAML")
    tu.add_argument(
        "--param", default="turn_penalty", help="parameter to tune (default: turn_penalty)"
    )
    tu.add_argument(
        "--values", required=True, metavar="V1,V2,...", help="comma-separated candidate values"
    )
    tu.add_argument(
        "--method",
        help="planning method (default: the scenario's when the parameter applies, "
        "else steering-lattice)",
    )
    tu.add_argument("--seeds", default="0", metavar="S1,S2,...", help="drive seeds (default: 0)")
    tu.add_argument(
        "--replanner",
        choices=REPLANNERS,
        help="re-planner of the drives (default: the method's: incremental where it has an "
        "incremental planner, else full)",
    )


def _plural(n: int, word: str) -> str:
    return f"{n} {word}{'' if n == 1 else 's'}"


def cmd_sweep(args: argparse.Namespace) -> int:
    """Run the sweep, write results, summary and plots, print the summary."""
    from .runner import run_sweep
    from .spec import load_spec

    if args.workers is not None and args.workers < 1:
        raise InvalidParameter(f"--workers: must be >= 1, got {args.workers}")
    timeout = getattr(args, "connect_timeout", 3.0)
    if not (math.isfinite(timeout) and timeout > 0):
        raise InvalidParameter(
            f"--connect-timeout: must be a finite number of seconds > 0, got {timeout:g}"
        )
    spec = load_spec(args.spec, reduced=bool(args.quick))
    out = args.out or f"sweep-{spec.name}{'-quick' if args.quick else ''}"
    res = run_sweep(
        spec,
        out,
        workers=args.workers,
        scheduler=args.scheduler,
        connect_timeout_s=getattr(args, "connect_timeout", 3.0),
    )
    print(res.summary, end="")
    files = [str(res.files["csv"]), str(res.files["summary"])]
    if not getattr(args, "no_plots", False):
        from ..viz.sweeps import save_sweep_plots

        files += [
            str(p)
            for p in save_sweep_plots(
                res.rows,
                res.out_dir,
                x=spec.plot_x,
                metrics=spec.plot_y,
                by=spec.plot_by,
                name=spec.name,
            )
        ]
    resumed = f", {res.n_skipped} from the journal" if res.n_skipped else ""
    print(
        f"\n{_plural(res.n_ran, 'run')} done{resumed} in {res.wall_s:.1f} s ({res.backend}, "
        f"{_plural(res.workers, 'worker')}); wrote {', '.join(files)}"
    )
    return 0


def cmd_tune(args: argparse.Namespace) -> int:
    """Tune one parameter by drive time and print the table."""
    from .tune import parse_values, tune

    values = parse_values(args.values)
    try:
        seeds = [int(s) for s in str(args.seeds).split(",") if s.strip()]
    except ValueError:
        raise InvalidParameter(
            f"--seeds: expected comma-separated integers, got {args.seeds!r}"
        ) from None
    kwargs: dict[str, Any] = {}
    if args.replanner:
        kwargs["replanner"] = args.replanner
    res = tune(args.scenario, args.param, values, method=args.method, seeds=seeds, **kwargs)
    print(f"{res.scenario}: {res.method}, {res.param} by drive time")
    print(res.table())
    if res.best_value is None:
        print("no value reached the goal on every drive")
        return 1
    best = res.best
    assert best is not None  # best_value is the value of a row that reached on every drive
    print(f"best {res.param} = {res.best_value} ({best.drive_time_s:.2f} s)")
    return 0
