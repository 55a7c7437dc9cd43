"""Execute a sweep: a warm local process pool (default) or a Dask distributed cluster; resume.

Execution
---------
* **Local pool** (``scheduler=None``): ``concurrent.futures.ProcessPoolExecutor`` with ``workers``
  spawned processes. Each worker's initializer imports terrapath and plans every method of the
  spec once on a small map (and drives once when the spec drives), so that the numba kernels are
  loaded from the on-disk cache once per worker, not once per run; a barrier holds the runs until
  every worker is warm, so timings and throughput figures exclude start-up. At most
  ``2 x workers`` runs are in flight. A worker that dies (killed, out of memory) breaks the pool:
  the runs it may have been running are retried one at a time in a fresh pool, and a run that
  kills its worker again is recorded as an error; every other run simply goes on. Workers end
  with the sweep: each watches a pipe whose only write end the sweep process holds, so when the
  sweep dies (SIGTERM, SIGKILL, a crash) its workers exit within milliseconds, and with them the
  forkserver and the resource tracker, instead of living on under init.
* **Dask** (``scheduler="tcp://host:8786"`` or ``"local"`` for a ``LocalCluster`` of ``workers``
  single-threaded worker processes): the same function runs on the cluster's workers
  (``client.run`` warms them first). An unreachable address raises
  :class:`~terrapath.errors.InvalidParameter` naming it after ``connect_timeout_s``.

Both give the same rows for the same spec: every column but :data:`~.sweep.TIMING_COLUMNS` is a
pure function of the run (drives use ``threaded=False``, the deterministic zero-latency model,
unless the spec says otherwise), and rows are sorted by run id.

Files (in ``out_dir``)
----------------------
* ``journal.jsonl`` -- one JSON line per completed run, appended and ``fsync``-ed as each run
  completes; re-running the sweep skips the runs found there (resume). A line cut short by a kill
  is dropped. An exclusive ``flock`` keeps two sweeps from writing the same journal.
* ``results.csv`` (and ``results.parquet`` when pyarrow is installed) -- the tidy table, one row
  per run, rebuilt from the journal; ``summary.md`` -- the Markdown summary. Each is written to a
  temporary file in the same folder and moved into place with ``os.replace``, so an interrupted
  sweep never leaves a half-written file.
"""

from __future__ import annotations

import csv
import io
import json
import math
import os
import secrets
import sys
import time
from collections import deque
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path as FsPath
from typing import Any

from ..errors import InvalidParameter, ScenarioError
from .spec import SweepSpec, load_spec
from .sweep import Run, columns, execute_run, expand, summary_tables

__all__ = [
    "Journal",
    "SweepResult",
    "atomic_write_bytes",
    "atomic_write_text",
    "run_sweep",
    "warm_worker",
]

JOURNAL_NAME = "journal.jsonl"
#: Every journal row has these; a line without them (cut short by hand or an old format) is
#: not a completed run, so the resume runs it again.
ROW_KEYS = ("run_id", "scenario", "method", "seed", "status")
_ORPHAN_EXIT = 75  # a pool worker whose sweep process has gone
_DIED = "WorkerDied: the worker process running this run died twice"


# ---------------------------------------------------------------------- atomic files
def atomic_write_bytes(path: str | os.PathLike[str], data: bytes) -> FsPath:
    """Write ``data`` to ``path`` atomically (temporary file in the same folder, then ``os.replace``)."""
    p = FsPath(path)
    p.parent.mkdir(parents=True, exist_ok=True)
    # os.open with mode 0o666 honours the umask (mkstemp would leave the file 0600).
    tmp = p.parent / f".{p.name}.{os.getpid()}.{secrets.token_hex(4)}.tmp"
    fd = os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o666)
    try:
        with os.fdopen(fd, "wb") as f:
            f.write(data)
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, p)
    except BaseException:
        try:
            os.unlink(tmp)
        except FileNotFoundError:
            pass
        raise
    return p


def atomic_write_text(path: str | os.PathLike[str], text: str) -> FsPath:
    """:func:`atomic_write_bytes` for UTF-8 text."""
    return atomic_write_bytes(path, text.encode("utf-8"))


# ---------------------------------------------------------------------- journal
class Journal:
    """Append-only JSON-lines record of completed runs (``flush`` + ``fsync`` per row)."""

    def __init__(self, path: str | os.PathLike[str]) -> None:
        self.path = FsPath(path)
        self._f: Any = None

    def read(self) -> dict[str, dict[str, Any]]:
        """Rows by run id (the first row of a run wins).

        A cut-short last line, a line that is not JSON and a row without every key of
        :data:`ROW_KEYS` are ignored: those runs are not complete and run again.
        """
        rows: dict[str, dict[str, Any]] = {}
        if not self.path.is_file():
            return rows
        with open(self.path, "rb") as f:
            for line in f:
                if not line.endswith(b"\n"):
                    break  # the process was killed while writing this line
                try:
                    row = json.loads(line)
                except ValueError:
                    continue
                if (
                    isinstance(row, dict)
                    and isinstance(row.get("run_id"), str)
                    and all(k in row for k in ROW_KEYS)
                ):
                    rows.setdefault(row["run_id"], row)
        return rows

    def __enter__(self) -> Journal:
        import fcntl

        self.path.parent.mkdir(parents=True, exist_ok=True)
        self._f = open(self.path, "ab+")
        try:
            fcntl.flock(self._f.fileno(), fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            self._f.close()
            raise InvalidParameter(
                f"--out: another sweep is writing {str(self.path)!r}; wait for it or choose another folder"
            ) from None
        # Drop a line cut short by an earlier kill, so that the next row starts on its own line.
        self._f.seek(0, os.SEEK_END)
        size = self._f.tell()
        if size:
            self._f.seek(0)
            data = self._f.read()
            keep = data.rfind(b"\n") + 1
            if keep != size:
                self._f.truncate(keep)
        self._f.seek(0, os.SEEK_END)
        return self

    def append(self, row: Mapping[str, Any]) -> None:
        line = json.dumps(dict(row), allow_nan=True, default=str) + "\n"
        self._f.write(line.encode("utf-8"))
        self._f.flush()
        os.fsync(self._f.fileno())

    def __exit__(self, *exc: Any) -> None:
        if self._f is not None:
            self._f.close()
            self._f = None


# ---------------------------------------------------------------------- workers
def warm_worker(
    methods: Sequence[str], drive: bool, replanners: Sequence[str] | None = None
) -> None:
    """Import terrapath and load every kernel the runs will call (once per worker process).

    :func:`terrapath.drive.warmup.warm_up` for the spec's methods (and their drives with
    ``replanners``, default each method's own); it never raises (a real run reports its own
    error).
    """
    from ..drive.warmup import warm_up

    try:
        warm_up(list(methods), drive=drive, replanners=replanners)
    except Exception:  # warm-up only
        pass


def _exit_with_parent(lifeline: Any) -> None:
    """Block on the pool's lifeline; end this worker at once when the sweep process is gone.

    Workers are forked by the forkserver, so their parent is not the sweep and
    ``PR_SET_PDEATHSIG`` cannot help. The sweep holds the lifeline's only write end: when it
    exits for any reason (SIGKILL included) the read end reports EOF here. ``os._exit`` skips
    clean-up on purpose -- a worker owns nothing that must be saved (the journal is the sweep's).
    """
    try:
        lifeline.recv_bytes()
    except (EOFError, OSError):
        pass
    os._exit(_ORPHAN_EXIT)


def _pool_init(methods: Sequence[str], drive: bool, barrier: Any, lifeline: Any) -> None:
    import threading

    threading.Thread(
        target=_exit_with_parent, args=(lifeline,), name="terrapath-lifeline", daemon=True
    ).start()
    warm_worker(methods, drive)
    try:
        barrier.wait(timeout=600)
    except Exception:  # a broken barrier (a sibling died while warming): go on unsynchronised
        pass


def _ready() -> int:
    return os.getpid()


def _context() -> Any:
    """The pool's start method: a forkserver that imported terrapath and loaded every kernel once.

    Workers fork from that single-threaded server (never from this process, which may hold
    threads), so a new pool -- the first of a sweep, or one that replaces a pool whose worker
    died -- starts warm in milliseconds. Platforms without forkserver spawn fresh workers.
    """
    import multiprocessing as mp

    try:
        ctx = mp.get_context("forkserver")
    except ValueError:
        return mp.get_context("spawn")
    ctx.set_forkserver_preload(["terrapath.experiments._preload"])
    return ctx


def _run_pool(
    runs: list[Run],
    workers: int,
    spec: SweepSpec,
    on_row: Callable[[dict], None],
    on_ready: Callable[[], None],
) -> int:
    """Run ``runs`` in a warm local pool; ``on_row`` is called (in this process) per completed run.

    Returns the number of pools replaced after a worker died.
    """
    from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
    from concurrent.futures.process import BrokenProcessPool

    ctx = _context()
    pending: deque[Run] = deque(runs)
    suspects: deque[Run] = deque()
    died: set[str] = set()
    first = True
    restarts = -1
    while pending or suspects:
        restarts += 1
        n = max(1, min(workers, len(pending) + len(suspects)))
        barrier = ctx.Barrier(n)
        lifeline_r, lifeline = ctx.Pipe(duplex=False)  # see _exit_with_parent
        pool = ProcessPoolExecutor(
            max_workers=n,
            mp_context=ctx,
            initializer=_pool_init,
            initargs=(tuple(spec.methods), spec.drive, barrier, lifeline_r),
        )
        in_flight: dict[Any, Run] = {}
        current: Run | None = None
        try:
            for ready in [pool.submit(_ready) for _ in range(n)]:
                ready.result()
            if first:
                on_ready()
                first = False
            # Runs that were in flight when a worker died: one at a time, to find the culprit.
            while suspects:
                current = suspects[0]
                row = pool.submit(execute_run, current).result()
                suspects.popleft()
                current = None
                on_row(row)
            while pending or in_flight:
                while pending and len(in_flight) < 2 * n:
                    # Submit before taking the run off the queue: submit() itself raises
                    # BrokenProcessPool once a worker has died, and the run must not be lost.
                    fut = pool.submit(execute_run, pending[0])
                    in_flight[fut] = pending.popleft()
                done, _ = wait(list(in_flight), return_when=FIRST_COMPLETED)
                for f in done:
                    r = in_flight.pop(f)
                    exc = f.exception()
                    if exc is not None:
                        in_flight[f] = r  # let the handler below see it
                        raise exc
                    on_row(f.result())
        except BrokenProcessPool:
            if current is not None:
                suspects.popleft()
                if current.run_id in died:
                    on_row(_error_row(current, _DIED))
                else:
                    died.add(current.run_id)
                    suspects.append(current)
            suspects.extend(r for r in in_flight.values() if r not in suspects)
        except BaseException:
            lifeline.close()  # interrupted: the workers stop now rather than finish their runs
            raise
        finally:
            pool.shutdown(wait=True, cancel_futures=True)
            lifeline.close()
            lifeline_r.close()
    return max(restarts, 0)


def _error_row(run: Run, message: str) -> dict[str, Any]:
    return {
        "run_id": run.run_id,
        "scenario": run.scenario.label,
        "method": run.method,
        **dict(run.params),
        "seed": run.seed,
        "status": "error",
        "error": message,
        "plan_total_s": 0.0,
        "run_wall_s": 0.0,
    }


def _dask_client(address: str, workers: int, connect_timeout_s: float) -> tuple[Any, Any]:
    try:
        from dask.distributed import Client, LocalCluster
    except ImportError:
        raise InvalidParameter(
            "--scheduler: Dask is not installed; install terrapath[dist] (dask[distributed])"
        ) from None
    import logging

    if address == "local":
        cluster = LocalCluster(
            n_workers=workers,
            threads_per_worker=1,
            processes=True,
            dashboard_address=None,
            silence_logs=logging.ERROR,
        )
        return Client(cluster), cluster
    try:
        return Client(address, timeout=f"{connect_timeout_s}s"), None
    except (OSError, TimeoutError, ValueError) as exc:
        raise InvalidParameter(
            f"--scheduler: cannot reach the Dask scheduler at {address!r} within {connect_timeout_s:g} s "
            f"({type(exc).__name__}: {str(exc).splitlines()[0] if str(exc) else 'no answer'})"
        ) from None


def _run_dask(
    runs: list[Run],
    address: str,
    workers: int,
    spec: SweepSpec,
    on_row: Callable[[dict], None],
    on_ready: Callable[[], None],
    connect_timeout_s: float,
) -> None:
    client, cluster = _dask_client(address, workers, connect_timeout_s)
    try:
        from dask.distributed import as_completed

        client.run(warm_worker, tuple(spec.methods), spec.drive)
        on_ready()
        by_key = {}
        futures = []
        for r in runs:
            f = client.submit(execute_run, r, key=f"terrapath-run-{r.run_id}", pure=False)
            by_key[f.key] = r
            futures.append(f)
        for f in as_completed(futures):
            try:
                row = f.result()
            except Exception as exc:  # e.g. KilledWorker after the cluster's retries
                row = _error_row(
                    by_key[f.key],
                    f"{type(exc).__name__}: {str(exc).splitlines()[0] if str(exc) else ''}",
                )
            on_row(row)
            f.release()
    finally:
        client.close()
        if cluster is not None:
            cluster.close()


# ---------------------------------------------------------------------- the sweep
@dataclass
class SweepResult:
    """What :func:`run_sweep` produced.

    Attributes
    ----------
    spec : SweepSpec
    rows : list of dict
        One per run, sorted by run id.
    out_dir : pathlib.Path
    files : dict
        ``{"journal", "csv", "summary", "parquet"?}`` -> path.
    summary : str
        The Markdown summary (also in ``summary.md``).
    n_ran, n_skipped : int
        Runs executed now, and runs found in the journal (resume).
    wall_s : float
        Whole call, seconds.
    run_wall_s : float
        From the moment every worker was warm to the last row, seconds (0 when nothing ran).
    workers : int
    backend : str
        ``"pool"``, ``"dask"`` or ``"none"`` (everything was in the journal).
    errors : list of dict
        The rows of failed runs.
    restarts : int
        Local pools replaced after a worker process died.
    """

    spec: SweepSpec
    rows: list[dict[str, Any]]
    out_dir: FsPath
    files: dict[str, FsPath]
    summary: str
    n_ran: int
    n_skipped: int
    wall_s: float
    run_wall_s: float
    workers: int
    backend: str
    errors: list[dict[str, Any]] = field(default_factory=list)
    restarts: int = 0

    @property
    def throughput_per_s(self) -> float:
        """Runs per second of warm execution."""
        return self.n_ran / self.run_wall_s if self.run_wall_s > 0 else math.nan


def _csv_text(cols: Sequence[str], rows: Iterable[Mapping[str, Any]]) -> str:
    buf = io.StringIO()
    w = csv.DictWriter(buf, fieldnames=list(cols), extrasaction="ignore", lineterminator="\n")
    w.writeheader()
    for r in rows:
        w.writerow(
            {
                c: (
                    ""
                    if r.get(c) is None
                    else (repr(r[c]) if isinstance(r.get(c), float) else r[c])
                )
                for c in cols
            }
        )
    return buf.getvalue()


def _write_parquet(
    path: FsPath, cols: Sequence[str], rows: Sequence[Mapping[str, Any]]
) -> FsPath | None:
    try:
        import pyarrow as pa
        import pyarrow.parquet as pq
    except ImportError:
        return None
    table = pa.table({c: [r.get(c) for r in rows] for c in cols})
    sink = pa.BufferOutputStream()
    pq.write_table(table, sink)
    return atomic_write_bytes(path, sink.getvalue().to_pybytes())


def run_sweep(
    spec: SweepSpec | str | os.PathLike[str],
    out_dir: str | os.PathLike[str] | None = None,
    *,
    workers: int | None = None,
    scheduler: str | None = None,
    reduced: bool = False,
    progress: bool | None = None,
    connect_timeout_s: float = 3.0,
) -> SweepResult:
    """Run (or resume) a sweep and write its tables.

    Parameters
    ----------
    spec : SweepSpec, built-in name or path
        A built-in spec name (``"report-methods"``...) or a spec YAML file.
    out_dir : path, optional
        Output folder; default ``sweep-<name>`` (``sweep-<name>-quick`` when reduced) in the
        current folder.
    workers : int, optional
        Worker processes (default: the CPU count).
    scheduler : str, optional
        ``None``: local process pool; ``"local"``: a Dask ``LocalCluster``; otherwise a Dask
        scheduler address.
    reduced : bool
        Use the spec's reduced (``quick:``) sizes (only when ``spec`` is a name or path).
    progress : bool, optional
        Show a tqdm progress bar with ETA; default: when stderr is a terminal.
    connect_timeout_s : float
        How long to try to reach a Dask scheduler.

    Returns
    -------
    SweepResult

    Raises
    ------
    ScenarioError
        Invalid spec (naming the YAML path), before anything runs.
    InvalidParameter
        Bad ``workers``, unreachable scheduler, or the folder is in use by another sweep.
    """
    t_start = time.perf_counter()
    if not isinstance(spec, SweepSpec):
        spec = load_spec(spec, reduced=reduced)
    if workers is None:
        workers = os.cpu_count() or 1
    if isinstance(workers, bool) or not isinstance(workers, int) or workers < 1:
        raise InvalidParameter(f"--workers: must be an integer >= 1, got {workers!r}")
    if scheduler is not None and (not isinstance(scheduler, str) or not scheduler.strip()):
        raise InvalidParameter(
            f"--scheduler: must be 'local' or a Dask scheduler address, got {scheduler!r}"
        )
    out = (
        FsPath(out_dir)
        if out_dir is not None
        else FsPath(f"sweep-{spec.name}{'-quick' if reduced else ''}")
    )
    if out.exists() and not out.is_dir():
        raise InvalidParameter(f"--out: {str(out)!r} exists and is not a folder")
    runs = expand(spec)
    if not runs:
        raise ScenarioError(f"{spec.source}: the sweep has no runs")
    ids = {r.run_id for r in runs}
    journal = Journal(out / JOURNAL_NAME)
    run_wall = 0.0
    backend = "none"
    restarts = 0
    with journal:
        done = {k: v for k, v in journal.read().items() if k in ids}
        todo = [r for r in runs if r.run_id not in done]
        n_skipped = len(runs) - len(todo)
        if todo:
            show = sys.stderr.isatty() if progress is None else progress
            bar = None
            if show:
                from tqdm import tqdm

                bar = tqdm(
                    total=len(runs),
                    initial=n_skipped,
                    desc=spec.name,
                    unit="run",
                    file=sys.stderr,
                    dynamic_ncols=True,
                )
            t_ready = [time.perf_counter()]

            def on_ready() -> None:
                t_ready[0] = time.perf_counter()

            def on_row(row: dict[str, Any]) -> None:
                if row["run_id"] in done:  # a retried run that had completed after all
                    return
                journal.append(row)
                done[row["run_id"]] = row
                if bar is not None:
                    bar.update(1)

            try:
                if scheduler is None:
                    backend = "pool"
                    restarts = _run_pool(todo, workers, spec, on_row, on_ready)
                else:
                    backend = "dask"
                    _run_dask(
                        todo, scheduler.strip(), workers, spec, on_row, on_ready, connect_timeout_s
                    )
            finally:
                if bar is not None:
                    bar.close()
            run_wall = time.perf_counter() - t_ready[0]
    rows = sorted((done[r.run_id] for r in runs if r.run_id in done), key=lambda r: r["run_id"])
    cols = columns(spec)
    files = {"journal": journal.path}
    files["csv"] = atomic_write_text(out / "results.csv", _csv_text(cols, rows))
    pq_path = _write_parquet(out / "results.parquet", cols, rows)
    if pq_path is not None:
        files["parquet"] = pq_path
    summary = summary_tables(spec, rows)
    files["summary"] = atomic_write_text(out / "summary.md", summary)
    return SweepResult(
        spec=spec,
        rows=rows,
        out_dir=out,
        files=files,
        summary=summary,
        n_ran=len(todo),
        n_skipped=n_skipped,
        wall_s=time.perf_counter() - t_start,
        run_wall_s=run_wall,
        workers=workers,
        backend=backend,
        errors=[r for r in rows if r.get("status") != "ok"],
        restarts=restarts,
    )


def read_results(path: str | os.PathLike[str]) -> list[dict[str, str]]:
    """Rows of a ``results.csv`` as strings (for comparisons and quick looks)."""
    with open(path, newline="", encoding="utf-8") as f:
        return list(csv.DictReader(f))
