"""Sweeps end to end: pool and Dask give identical tables, failures are rows, resume after a
killed process or a killed worker completes without duplicates, writes are atomic, the built-in
report studies run on reduced sizes, an unreachable scheduler is named."""

from __future__ import annotations

import csv
import json
import os
import signal
import subprocess
import sys
import time

import pytest
import yaml

from terrapath.errors import InvalidParameter
from terrapath.experiments.runner import Journal, atomic_write_text, run_sweep
from terrapath.experiments.spec import BUILTIN_SPECS, load_spec, spec_from_dict
from terrapath.experiments.sweep import TIMING_COLUMNS

SMALL = {
    "name": "small",
    "scenarios": ["seed-field-hidden"],
    "methods": ["astar"],
    "params": {"heuristic_weight": {"values": [1.0, 2.0]}, "replanner": {"values": ["local"]}},
    "measure": {"runs": 1},
}


def _csv(path):
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def _strip(rows):
    return [{k: v for k, v in r.items() if k not in TIMING_COLUMNS} for r in rows]


def test_pool_and_dask_local_cluster_give_identical_tables(tmp_path):
    pytest.importorskip("dask.distributed")
    spec = spec_from_dict(SMALL, source="small.yaml")
    a = run_sweep(spec, tmp_path / "pool", workers=2)
    b = run_sweep(spec, tmp_path / "dask", workers=2, scheduler="local")
    assert a.backend == "pool" and b.backend == "dask"
    ta, tb = _csv(a.files["csv"]), _csv(b.files["csv"])
    assert len(ta) == spec.n_runs == 2
    assert _strip(ta) == _strip(tb)
    assert all(r["status"] == "ok" for r in ta), [r["error"] for r in ta]
    # The drive metrics are there and meaningful: the hidden obstacles force re-plans.
    assert all(r["drive_outcome"] == "reached" for r in ta)
    assert all(int(r["replans"]) >= 1 for r in ta)


def test_failed_run_is_a_row_not_fatal(tmp_path):
    spec = spec_from_dict(
        {
            "scenarios": ["open-field"],
            "methods": ["astar"],
            "params": {"resolution_m": [1.0, 3.0]},
            "measure": {"runs": 1},
        }
    )
    res = run_sweep(spec, tmp_path / "out", workers=1)
    ok, bad = res.rows
    assert ok["status"] == "ok" and ok["length_m"] > 0
    assert (
        bad["status"] == "error"
        and "resolution_m" in bad["error"]
        and "ScenarioError" in bad["error"]
    )
    assert "Failed runs" in res.summary


def test_unreachable_scheduler_is_named(tmp_path):
    pytest.importorskip("dask.distributed")
    spec = spec_from_dict({**SMALL, "params": {}})
    with pytest.raises(InvalidParameter, match=r"tcp://127\.0\.0\.1:9"):
        run_sweep(spec, tmp_path / "out", scheduler="tcp://127.0.0.1:9", connect_timeout_s=1.0)


def test_atomic_write_leaves_old_file_or_new_never_half(tmp_path, monkeypatch):
    target = tmp_path / "results.csv"
    atomic_write_text(target, "old\n")

    def boom(fd):
        raise OSError("disk full")

    monkeypatch.setattr(os, "fsync", boom)
    with pytest.raises(OSError):
        atomic_write_text(target, "new" * 1000)
    assert target.read_text() == "old\n"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["results.csv"]  # no temporary left behind


def test_journal_drops_a_line_cut_short_by_a_kill(tmp_path):
    path = tmp_path / "journal.jsonl"
    row = {"scenario": "s", "method": "astar", "seed": 0, "status": "ok"}
    first = json.dumps({"run_id": "00000-a", **row}).encode()
    path.write_bytes(first + b'\n{"run_id": "00001-b", "scenario"')
    j = Journal(path)
    assert list(j.read()) == ["00000-a"]
    with j:
        j.append({"run_id": "00001-b", **row})
    assert [json.loads(line)["run_id"] for line in path.read_text().splitlines()] == [
        "00000-a",
        "00001-b",
    ]


SLOW = {
    "name": "slow",
    "scenarios": ["seed-field"],
    "methods": ["astar", "theta-star"],
    "params": {"heuristic_weight": {"values": [1.0, 1.5, 2.0, 3.0, 4.0, 5.0]}},
    "measure": {"runs": 25},  # about 0.2 s a run: time to interrupt the sweep part-way
}

_CHILD = """
import sys
from terrapath.experiments.runner import run_sweep
res = run_sweep(sys.argv[1], sys.argv[2], workers=int(sys.argv[3]), progress=False)
print("restarts", res.restarts)
"""


def _start(tmp_path, workers):
    spec = tmp_path / "slow.yaml"
    spec.write_text(yaml.safe_dump(SLOW))
    out = tmp_path / "out"
    proc = subprocess.Popen(
        [sys.executable, "-c", _CHILD, str(spec), str(out), str(workers)],
        start_new_session=True,
        stdout=subprocess.PIPE,
        text=True,
    )
    return spec, out, proc


def _wait_rows(journal, n, proc, timeout=120.0):
    t0 = time.monotonic()
    while time.monotonic() - t0 < timeout:
        if journal.is_file() and journal.read_bytes().count(b"\n") >= n:
            return
        if proc.poll() is not None:
            pytest.fail(f"sweep exited early with {proc.returncode}")
        time.sleep(0.05)
    pytest.fail("sweep did not journal rows in time")


def test_resume_after_killed_process_completes_without_duplicates(tmp_path):
    spec, out, proc = _start(tmp_path, 1)
    try:
        _wait_rows(out / "journal.jsonl", 3, proc)
    finally:
        os.killpg(proc.pid, signal.SIGKILL)  # the sweep and its worker (its own session)
        proc.wait()
    journaled = out.joinpath("journal.jsonl").read_bytes().count(b"\n")
    assert 3 <= journaled < 12
    assert not (out / "results.csv").exists()  # never a half-written table
    res = run_sweep(spec, out, workers=1)
    assert res.n_skipped >= journaled and res.n_skipped + res.n_ran == 12
    rows = _csv(res.files["csv"])
    ids = [r["run_id"] for r in rows]
    assert len(ids) == 12 == len(set(ids)) and ids == sorted(ids)
    assert all(r["status"] == "ok" for r in rows)
    again = run_sweep(spec, out, workers=1)  # everything journaled: nothing runs
    assert again.n_ran == 0 and _strip(_csv(again.files["csv"])) == _strip(rows)


def test_killed_worker_is_survived_without_duplicates(tmp_path):
    psutil = pytest.importorskip("psutil")
    spec, out, proc = _start(tmp_path, 2)
    try:
        _wait_rows(out / "journal.jsonl", 1, proc)
        # Pool workers are forked by the pool's forkserver (spawned children where there is none).
        kids = psutil.Process(proc.pid).children()
        servers = [p for p in kids if "forkserver" in " ".join(p.cmdline())]
        workers = (
            servers[0].children()
            if servers
            else [
                p
                for p in kids
                if "spawn_main" in " ".join(p.cmdline())
                and "resource_tracker" not in " ".join(p.cmdline())
            ]
        )
        assert workers, "no pool worker found"
        assert proc.poll() is None
        workers[0].kill()
        stdout, _ = proc.communicate(timeout=180)
        assert proc.returncode == 0
        assert "restarts 1" in stdout  # the pool broke and was replaced
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait()
    rows = _csv(out / "results.csv")
    ids = [r["run_id"] for r in rows]
    assert len(ids) == 12 == len(set(ids))
    assert all(r["status"] == "ok" for r in rows), [r["error"] for r in rows]
    lines = out.joinpath("journal.jsonl").read_text().splitlines()
    assert len(lines) == 12  # the killed worker's runs were re-run, not journaled twice


@pytest.mark.parametrize("name", BUILTIN_SPECS)
def test_builtin_report_specs_run_end_to_end_reduced(tmp_path, name):
    res = run_sweep(name, tmp_path / name, workers=1, reduced=True, progress=False)
    spec = load_spec(name, reduced=True)
    assert len(res.rows) == spec.n_runs
    assert all(r["status"] == "ok" for r in res.rows), [r["error"] for r in res.rows]
    assert all(r["length_m"] > 0 and r["time_ms"] > 0 for r in res.rows)
    for m in spec.methods:
        assert f"| {m} |" in res.summary
    if spec.drive:
        assert all(r["drive_outcome"] == "reached" and r["drive_time_s"] > 0 for r in res.rows)
    if name == "report-node-size":  # finer cells: more nodes to search
        exp = {r["resolution_m"]: r["expansions"] for r in res.rows}
        assert exp[0.5] > exp[1.0] > exp[2.0]
    if name == "report-methods":
        assert "time_ms vs astar" in res.summary


def _descendants(pid):
    """Every live descendant of ``pid`` (read from /proc; zombies count as gone)."""
    kids = {}
    for d in os.listdir("/proc"):
        if d.isdigit():
            try:
                with open(f"/proc/{d}/stat") as f:
                    stat = f.read()
            except OSError:
                continue
            fields = stat.rsplit(")", 1)[1].split()
            kids.setdefault(int(fields[1]), []).append(int(d))
    out, todo = [], [pid]
    while todo:
        for k in kids.get(todo.pop(), []):
            out.append(k)
            todo.append(k)
    return out


def _alive(pid):
    try:
        with open(f"/proc/{pid}/stat") as f:
            return f.read().rsplit(")", 1)[1].split()[0] != "Z"
    except OSError:
        return False


@pytest.mark.skipif(not os.path.isdir("/proc"), reason="needs /proc to find the sweep's processes")
@pytest.mark.parametrize("sig", [signal.SIGKILL, signal.SIGTERM])
def test_no_process_outlives_a_killed_sweep(tmp_path, sig):
    spec, out, proc = _start(tmp_path, 2)
    try:
        _wait_rows(out / "journal.jsonl", 1, proc)
        family = _descendants(proc.pid)  # forkserver, its workers, the resource tracker
        assert len(family) >= 3, family
        os.kill(proc.pid, sig)  # the sweep process alone, not its process group
        proc.wait(timeout=30)
        t0 = time.monotonic()
        while time.monotonic() - t0 < 20 and any(_alive(p) for p in family):
            time.sleep(0.05)
        assert not [p for p in family if _alive(p)], "processes outlived their sweep"
    finally:
        os.killpg(proc.pid, signal.SIGKILL)
        proc.wait()
    res = run_sweep(spec, out, workers=1, progress=False)  # and the resume still completes
    assert res.n_skipped + res.n_ran == 12 and all(r["status"] == "ok" for r in res.rows)


def test_a_journal_line_without_a_complete_row_is_run_again(tmp_path):
    spec = spec_from_dict(SMALL)
    first = run_sweep(spec, tmp_path, workers=1, progress=False)
    path = tmp_path / "journal.jsonl"
    lines = path.read_text().splitlines()
    bare = json.dumps({"run_id": json.loads(lines[0])["run_id"]})
    path.write_text("\n".join([bare, *lines[1:]]) + "\n")
    res = run_sweep(spec, tmp_path, workers=1, progress=False)
    assert res.n_ran == 1 and res.n_skipped == len(lines) - 1
    assert _strip(_csv(res.files["csv"])) == _strip(_csv(first.files["csv"]))
