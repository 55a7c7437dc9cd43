"""Every ``terrapath`` subcommand with every kind of bad argument (issues 12 and 13).

Each row of :data:`ROWS` is one invocation that must end with exit code 2 and exactly one
non-empty stderr line ``terrapath: error: ...`` naming what was wrong, with no traceback, nothing
on stdout and no file written. The rows run in-process through :func:`terrapath.cli.main`
(fast); :data:`SUBPROCESS_ROWS` run again as real processes (``python -m terrapath``).

Then: outputs are checked before anything is loaded or planned, path exports name the user's
path on a write error and get the mode a plain ``open()`` gives, ``drive --inflate`` and
``compare --inflate`` mean what ``plan --inflate`` means, and ``--vehicle`` on a scenario with
elevation derives its terrain cost for that vehicle (``Scenario.with_vehicle``).
"""

from __future__ import annotations

import json
import os
import stat
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import terrapath as tp
from terrapath.cli import _build_parser, main

# ---------------------------------------------------------------------- the bad inputs
# {d}: a folder of input files (see ``files``), {o}: an empty folder for outputs.
ROWS: list[tuple[str, list[str]]] = [
    # the command itself
    ("frobnicate", ["invalid choice", "frobnicate"]),
    ("methods", ["invalid choice", "methods"]),
    ("--bogus", ["unrecognized arguments", "--bogus"]),
    ("--version extra", ["invalid choice", "extra"]),
    # plan: flags and values
    ("plan", ["SCENARIO"]),
    ("plan seed-field --bogus", ["unrecognized arguments", "--bogus"]),
    ("plan seed-field --start 1", ["--start", "expected 2 arguments"]),
    ("plan seed-field --start a b", ["--start", "'a'"]),
    ("plan seed-field --start 1 2 3", ["unrecognized arguments", "3"]),
    ("plan seed-field --start nan 5", ["start", "finite"]),
    ("plan seed-field --start inf 5", ["start", "finite"]),
    ("plan seed-field --start -5 5", ["start", "outside the map"]),
    ("plan seed-field --goal 1e9 1e9", ["goal", "outside the map"]),
    ("plan seed-field --heading nan", ["--heading", "finite"]),
    ("plan seed-field --heading x", ["--heading", "'x'"]),
    ("plan seed-field --goal-heading inf", ["--goal-heading", "finite"]),
    ("plan seed-field --method nope", ["--method", "'nope'", "astar"]),
    ("plan seed-field --objective fast", ["--objective", "fast"]),
    ("plan seed-field --inflate -1", ["--inflate", ">= 0", "-1"]),
    ("plan seed-field --inflate nan", ["--inflate", "nan"]),
    ("plan seed-field --inflate inf", ["--inflate", "inf"]),
    ("plan seed-field --inflate x", ["--inflate", "'x'"]),
    ("plan seed-field --unknown-cost 5", ["--unknown-cost", "seed-field"]),
    ("plan {d}/ok.npy --start 1 1 --goal 2 2 --unknown-cost 5", ["--unknown-cost", "ok.npy"]),
    ("plan seed-field --lonlat --start 1 2", ["--lonlat", "CRS"]),
    ("plan seed-field --dem", ["--dem", "seed-field"]),
    # plan: vehicles
    ("plan seed-field --vehicle tank", ["--vehicle", "tank", "quad-bike"]),
    ("plan seed-field --vehicle {d}/missing.yaml", ["--vehicle", "missing.yaml", "not found"]),
    ("plan seed-field --vehicle {d}/badveh.yaml", ["--vehicle", "length_m", "-1"]),
    ("plan seed-field --vehicle {d}/listveh.yaml", ["--vehicle", "mapping"]),
    ("plan seed-field --vehicle {d}/empty.yaml", ["--vehicle", "mapping"]),
    # plan: scenarios and map files
    ("plan nosuch", ["nosuch", "seed-field"]),
    ("plan {d}/bad.yaml", ["bad.yaml", "YAML", "line 2"]),
    ("plan {d}/empty.yaml", ["empty.yaml", "empty"]),
    ("plan {d}/unknownkey.yaml", ["bogus", "unknown key"]),
    ("plan {d}/badutf8.yaml", ["badutf8.yaml"]),
    ("plan {d}/adir.yaml", ["adir.yaml"]),
    ("plan {d}/missing.npy --start 1 1 --goal 2 2", ["missing.npy", "not found"]),
    ("plan {d}/garbage.npy --start 1 1 --goal 2 2", ["garbage.npy"]),
    ("plan {d}/afile --start 1 1 --goal 2 2", ["afile", "extension"]),
    ("plan {d}/ok.npy", ["--start", "--goal"]),
    ("plan {d}/ok.npy --start 1 1", ["--start", "--goal"]),
    ("plan {d}/ok.npy --start 1 1 --goal 50 50", ["goal", "outside the map"]),
    ("plan {d}/ok.npy --start 1 1 --goal 2 2 --heading inf", ["--heading"]),
    # plan: -o KEY=VALUE
    ("plan seed-field -o nokey=1", ["-o nokey", "not an option", "heuristic_weight"]),
    ("plan seed-field --method hybrid-astar -o goal_heading=90", ["--goal-heading"]),
    ("plan seed-field -o vehicle=car", ["-o vehicle", "--vehicle"]),
    ("plan seed-field -o =1", ["--option", "KEY=VALUE"]),
    ("plan seed-field -o justkey", ["--option", "KEY=VALUE", "justkey"]),
    ("plan seed-field -o", ["-o", "expected one argument"]),
    ("plan seed-field -o heuristic_weight=abc", ["heuristic_weight", "abc"]),
    ("plan seed-field -o heuristic_weight=-1", ["heuristic_weight", ">= 1"]),
    ("plan seed-field -o heuristic_weight=nan", ["heuristic_weight"]),
    ("plan seed-field -o heuristic_weight=.inf", ["heuristic_weight"]),
    ("plan seed-field -o max_expansions=0", ["max_expansions", ">= 1"]),
    ("plan seed-field -o max_time_s=-1", ["max_time_s"]),
    # plan: outputs (checked before anything is loaded)
    ("plan seed-field --plot {o}/p.xyz", ["--plot", ".xyz", ".png"]),
    ("plan seed-field --plot {o}/noext", ["--plot", "(none)"]),
    ("plan seed-field --speed-profile {o}/s.xyz", ["--speed-profile", ".xyz"]),
    ("plan seed-field --out {o}/p.xyz", ["--out", ".xyz", ".geojson"]),
    ("plan seed-field --out {o}/noext", ["--out", "''"]),
    ("plan seed-field --out {d}/afile/x.csv", ["--out", "afile", "is a file, not a folder"]),
    ("plan seed-field --plot {d}/afile/x.png", ["--plot", "afile", "is a file, not a folder"]),
    ("plan seed-field --out {d}/adir.json", ["--out", "adir.json", "is a folder"]),
    # plan: flags that conflict or need another
    ("plan seed-field --index 3", ["--index", "--scen"]),
    ("plan seed-field --show-expanded", ["--show-expanded", "--plot"]),
    ("plan seed-field --crop", ["--crop", "--plot"]),
    (
        "plan maze-yard --method theta-star --show-expanded --plot {o}/e.png",
        ["--show-expanded", "theta-star", "record_expanded", "astar"],
    ),
    # plan --scen (Moving AI queries)
    ("plan seed-field --scen {d}/small.scen --index 0", ["--scen", ".map"]),
    ("plan {d}/small.map --scen {d}/small.scen", ["--index"]),
    ("plan {d}/small.map --scen {d}/small.scen --index 5", ["--index", "5", "1 queries"]),
    ("plan {d}/small.map --scen {d}/small.scen --index -1", ["--index", "-1"]),
    ("plan {d}/small.map --scen {d}/small.scen --index x", ["--index", "'x'"]),
    ("plan {d}/small.map --scen {d}/small.scen --index 2:1", ["--index", "'2:1'"]),
    ("plan {d}/small.map --scen {d}/missing.scen --index 0", ["missing.scen"]),
    ("plan {d}/small.map --scen {d}/empty.scen --index 0", ["empty.scen", "no queries"]),
    ("plan {d}/small.map --scen {d}/garbled.scen --index 0", ["garbled.scen", "fields"]),
    ("plan {d}/small.map --scen {d}/wrongsize.scen --index 0", ["9 x 9", "4 x 4"]),
    ("plan {d}/small.map --scen {d}/offmap.scen --index 0", ["goal", "outside the map"]),
    ("plan {d}/small.map --scen {d}/small.scen --index 0 --start 1 1", ["--scen", "--start"]),
    ("plan {d}/small.map --scen {d}/small.scen --index 0 --vehicle car", ["--scen", "--vehicle"]),
    ("plan {d}/small.map --scen {d}/small.scen --index 0 --inflate 1", ["--scen", "--inflate"]),
    ("plan {d}/small.map --scen {d}/small.scen --index 0 --heading 0", ["--scen", "--heading"]),
    ("plan {d}/small.map --scen {d}/small.scen --index 0 --objective time", ["--objective"]),
    ("plan {d}/small.map --scen {d}/small.scen --index 0 --plot {o}/a.png", ["--scen", "--plot"]),
    ("plan {d}/small.map --scen {d}/small.scen --index 0 -o nokey=1", ["-o nokey"]),
    ("plan {d}/small.map --scen {d}/small.scen --index 0 --method nope", ["--method", "nope"]),
    # show
    ("show seed-field", ["--plot"]),
    ("show seed-field --plot", ["--plot", "expected one argument"]),
    ("show seed-field --plot {o}/x.xyz", ["--plot", ".xyz"]),
    ("show {d}/ok.npy --plot {o}/x.xyz", ["--plot", ".xyz"]),
    ("show seed-field --plot {o}/noext", ["--plot", "(none)"]),
    ("show seed-field --plot {d}/afile/x.png", ["--plot", "is a file, not a folder"]),
    ("show seed-field --plot {d}/adir.json", ["--plot", ".json"]),
    ("show nosuch --plot {o}/a.png", ["nosuch"]),
    ("show {d}/garbage.npy --plot {o}/a.png", ["garbage.npy"]),
    ("show {d}/ok.npy --plot {o}/a.png --start 1 1", ["--start", "--goal"]),
    ("show seed-field --plot {o}/a.png --start 500 1", ["start", "outside the map"]),
    ("show seed-field --plot {o}/a.png --vehicle car", ["unrecognized arguments", "--vehicle"]),
    # compare
    ("compare", ["SCENARIO"]),
    ("compare seed-field --runs 0", ["--runs", ">= 1", "0"]),
    ("compare seed-field --runs -1", ["--runs", "-1"]),
    ("compare seed-field --runs x", ["--runs", "'x'"]),
    ("compare seed-field --methods nope", ["--methods", "nope"]),
    ("compare seed-field --methods ,", ["--methods", "','"]),
    ("compare seed-field --methods astar,astar", ["--methods", "'astar'", "more than once"]),
    ("compare seed-field --table xml", ["--table", "xml"]),
    ("compare seed-field --objective fast", ["--objective", "fast"]),
    ("compare seed-field --plot {o}/c.xyz", ["--plot", ".xyz"]),
    ("compare seed-field --plot {d}/afile/c.png", ["--plot", "is a file, not a folder"]),
    ("compare seed-field --crop", ["--crop", "--plot"]),
    ("compare seed-field --vehicle tank", ["--vehicle", "tank"]),
    ("compare seed-field --goal-heading nan", ["--goal-heading"]),
    ("compare seed-field --unknown-cost 1", ["--unknown-cost"]),
    ("compare seed-field --inflate -1", ["--inflate", "-1"]),
    ("compare seed-field --inflate nan", ["--inflate", "nan"]),
    ("compare {d}/ok.npy", ["--start", "--goal"]),
    ("compare seed-field --methods astar --start 1000 1", ["start", "outside the map"]),
    # drive
    ("drive", ["SCENARIO"]),
    ("drive seed-field --replanner nope", ["--replanner", "nope"]),
    ("drive seed-field --seed x", ["--seed", "'x'"]),
    ("drive seed-field --seed -1", ["seed", ">= 0", "-1"]),
    ("drive seed-field --seed 1.5", ["--seed", "'1.5'"]),
    ("drive seed-field --method nope", ["method", "nope"]),
    ("drive seed-field --vehicle tank", ["--vehicle", "tank"]),
    ("drive seed-field --inflate -1", ["--inflate", "-1"]),
    ("drive seed-field --inflate nan", ["--inflate", "nan"]),
    ("drive seed-field --goal-heading nan", ["--goal-heading"]),
    ("drive seed-field --crop", ["--crop", "--plot", "--animate"]),
    ("drive seed-field --animate {o}/d.avi", ["--animate", "d.avi", ".gif"]),
    ("drive seed-field --animate {d}/afile/d.gif", ["--animate", "is a file, not a folder"]),
    ("drive seed-field --plot {o}/d.xyz", ["--plot", ".xyz"]),
    ("drive seed-field --log {d}/afile/d.jsonl", ["--log", "is a file, not a folder"]),
    ("drive seed-field --log {d}/adir.json", ["--log", "adir.json", "is a folder"]),
    ("drive nowhere", ["nowhere"]),
    ("drive {d}/bad.yaml", ["bad.yaml", "YAML"]),
    ("drive {d}/ok.npy", ["--start", "--goal"]),
    ("drive {d}/ok.npy --start 1 1 --goal 1000 2", ["goal", "outside the map"]),
    # demo
    ("demo --bogus", ["unrecognized arguments", "--bogus"]),
    ("demo --out", ["--out", "expected one argument"]),
    ("demo --out {d}/afile", ["--out", "afile", "is a file; expected a folder"]),
    ("demo --out {d}/afile/sub", ["--out", "is a file, not a folder"]),
    # options
    ("options", ["METHOD"]),
    ("options nope", ["METHOD", "nope", "astar"]),
    ("options astar extra", ["unrecognized arguments", "extra"]),
    ("options astar --markdown extra", ["unrecognized arguments", "extra"]),
    # sweep
    ("sweep", ["SPEC"]),
    ("sweep nosuch-spec", ["nosuch-spec", "report-methods"]),
    ("sweep {d}/bad.yaml", ["bad.yaml", "YAML"]),
    ("sweep {d}/badspec.yaml", ["badspec.yaml", "bogus"]),
    ("sweep {d}/adir.yaml", ["adir.yaml"]),
    ("sweep report-methods --workers 0", ["--workers", ">= 1", "0"]),
    ("sweep report-methods --workers -3", ["--workers", "-3"]),
    ("sweep report-methods --workers x", ["--workers", "'x'"]),
    ("sweep report-methods --connect-timeout x", ["--connect-timeout", "'x'"]),
    ("sweep report-methods --connect-timeout -1", ["--connect-timeout", "> 0", "-1"]),
    ("sweep report-methods --connect-timeout nan", ["--connect-timeout", "nan"]),
    ("sweep report-methods --out {d}/afile", ["--out", "afile", "not a folder"]),
    # tune
    ("tune", ["SCENARIO"]),
    ("tune seed-field", ["--values"]),
    ("tune seed-field --values a,b", ["--values", "turn_penalty", "'a'"]),
    ("tune seed-field --values ,", ["--values", "','"]),
    ("tune seed-field --values nan", ["--values", "nan"]),
    ("tune seed-field --values 0 --param steering_weight", ["steering_weight", "> 0"]),
    ("tune seed-field --values 1,2 --param nope", ["--param", "nope"]),
    ("tune seed-field --values 1 --seeds a", ["--seeds", "'a'"]),
    ("tune seed-field --values 1 --seeds -1", ["--seeds", "-1"]),
    ("tune seed-field --values 1 --replanner nope", ["--replanner", "nope"]),
    ("tune seed-field --values 1,2 --method nope", ["--method", "nope"]),
    ("tune nosuch --values 1", ["nosuch"]),
    ("tune {d}/bad.yaml --values 1", ["bad.yaml", "line 2"]),
]

#: Rows run again as real processes: one or more of each subcommand, and every one that once
#: printed a traceback (issue 13: --plot out.xyz, tune --values a,b, -o goal_heading=90).
SUBPROCESS_ROWS = [
    "frobnicate",
    "plan seed-field --plot {o}/p.xyz",
    "plan seed-field --method hybrid-astar -o goal_heading=90",
    "plan seed-field --start nan 5",
    "plan {d}/ok.npy --start 1 1",
    "plan seed-field --out {d}/afile/x.csv",
    "plan {d}/small.map --scen {d}/garbled.scen --index 0",
    "show seed-field --plot {o}/x.xyz",
    "compare seed-field --runs 0",
    "drive seed-field --plot {o}/d.xyz",
    "drive seed-field --replanner nope",
    "demo --out {d}/afile",
    "options nope",
    "sweep report-methods --workers 0",
    "sweep {d}/bad.yaml",
    "tune seed-field --values a,b",
]


def _subcommands() -> list[str]:
    import argparse

    parser = _build_parser()
    action = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    return sorted(action.choices)


@pytest.fixture(scope="module")
def files(tmp_path_factory) -> Path:
    """The input files the rows name as ``{d}/...``."""
    d = tmp_path_factory.mktemp("inputs")
    np.save(d / "ok.npy", np.ones((20, 20)))
    (d / "garbage.npy").write_bytes(bytes(range(256)) * 2)
    (d / "afile").write_text("a plain file\n")
    (d / "adir.yaml").mkdir()
    (d / "adir.json").mkdir()
    (d / "bad.yaml").write_text("garbage: [\n")
    (d / "empty.yaml").write_text("")
    (d / "badutf8.yaml").write_bytes(b"\xff\xfe\x00garbage: \x80\x81\n")
    (d / "unknownkey.yaml").write_text(
        "map: {size_m: [10, 10], resolution_m: 1}\nstart: {x: 1, y: 1}\ngoal: {x: 8, y: 8}\n"
        "bogus: 3\n"
    )
    (d / "badveh.yaml").write_text("length_m: -1\n")
    (d / "listveh.yaml").write_text("[1, 2]\n")
    (d / "badspec.yaml").write_text("name: x\nbogus: 1\n")
    (d / "small.map").write_text("type octile\nheight 4\nwidth 4\nmap\n" + "....\n" * 4)
    q = "0\tsmall.map\t{w}\t{h}\t0\t0\t{gx}\t3\t4.24264069\n"
    (d / "small.scen").write_text("version 1\n" + q.format(w=4, h=4, gx=3))
    (d / "wrongsize.scen").write_text("version 1\n" + q.format(w=9, h=9, gx=3))
    (d / "offmap.scen").write_text("version 1\n" + q.format(w=4, h=4, gx=30))
    (d / "empty.scen").write_text("version 1\n")
    (d / "garbled.scen").write_text("version 1\n0\tsmall.map\tx\n")
    return d


def _argv(row: str, d: Path, o: Path) -> list[str]:
    return [a.replace("{d}", str(d)).replace("{o}", str(o)) for a in row.split()]


def _one_error_line(err: str, needles: list[str]) -> str:
    assert "Traceback" not in err, err
    lines = [ln for ln in err.splitlines() if ln.strip()]
    assert len(lines) == 1, err
    line = lines[0]
    assert line.startswith("terrapath: error: ") and len(line) > len("terrapath: error: "), line
    for n in needles:
        assert n in line, (n, line)
    return line


def _no_files(folder: Path) -> list[str]:
    return sorted(str(p.relative_to(folder)) for p in folder.rglob("*"))


@pytest.mark.parametrize(("row", "needles"), ROWS, ids=[r for r, _ in ROWS])
def test_bad_argument_is_one_line_and_exit_2(row, needles, files, tmp_path, monkeypatch, capsys):
    out_dir = tmp_path / "out"
    out_dir.mkdir()
    monkeypatch.chdir(tmp_path)  # anything written by mistake lands here
    code = main(_argv(row, files, out_dir))
    out, err = capsys.readouterr()
    assert code == 2, (code, out, err)
    _one_error_line(err, needles)
    assert out == ""
    assert _no_files(tmp_path) == ["out"]  # nothing written, no folder made


def test_every_subcommand_has_rows():
    """The table covers every subcommand (a new one without rows fails here)."""
    covered = {r.split()[0] for r, _ in ROWS}
    missing = [c for c in _subcommands() if c not in covered and c != "serve"]
    assert not missing, f"add bad-argument rows for: {missing}"


@pytest.mark.parametrize("command", _subcommands())
def test_every_subcommand_rejects_an_unknown_flag(command, capsys):
    code = main([command, "--no-such-flag"])
    assert code == 2
    _one_error_line(capsys.readouterr().err, [])


@pytest.fixture(scope="module")
def processes(files, tmp_path_factory) -> dict[str, tuple[subprocess.CompletedProcess, Path]]:
    """Every row of SUBPROCESS_ROWS run as ``python -m terrapath``, a few at a time (each
    process spends most of its second importing)."""
    from concurrent.futures import ThreadPoolExecutor

    def run(row: str) -> tuple[subprocess.CompletedProcess, Path]:
        cwd = tmp_path_factory.mktemp("proc")
        (cwd / "out").mkdir()
        proc = subprocess.run(
            [sys.executable, "-m", "terrapath", *_argv(row, files, cwd / "out")],
            cwd=cwd,
            capture_output=True,
            text=True,
            timeout=300,
        )
        return proc, cwd

    with ThreadPoolExecutor(max_workers=4) as pool:
        return dict(zip(SUBPROCESS_ROWS, pool.map(run, SUBPROCESS_ROWS), strict=True))


@pytest.mark.parametrize("row", SUBPROCESS_ROWS)
def test_bad_argument_as_a_process(row, processes):
    proc, cwd = processes[row]
    assert proc.returncode == 2, (proc.returncode, proc.stdout, proc.stderr)
    _one_error_line(proc.stderr, [])
    assert proc.stdout == ""
    assert _no_files(cwd) == ["out"]


def test_outputs_are_checked_before_anything_is_loaded(files, tmp_path, monkeypatch, capsys):
    """A bad --plot/--out/--log fails before the scenario is loaded or anything planned."""
    import terrapath.cli as cli

    def loaded(*a, **k):
        raise AssertionError("the scenario was loaded before the outputs were checked")

    monkeypatch.setattr(cli, "_target", loaded)
    for argv in (
        ["plan", "seed-field", "--plot", str(tmp_path / "p.xyz")],
        ["plan", "seed-field", "--speed-profile", str(tmp_path / "s.xyz")],
        ["plan", "seed-field", "--out", str(tmp_path / "p.xyz")],
        ["plan", "seed-field", "--out", str(files / "afile" / "p.csv")],
        ["show", "seed-field", "--plot", str(tmp_path / "p.xyz")],
        ["compare", "seed-field", "--plot", str(tmp_path / "p.xyz")],
        ["drive", "seed-field", "--plot", str(tmp_path / "p.xyz")],
        ["drive", "seed-field", "--log", str(files / "afile" / "d.jsonl")],
        ["drive", "seed-field", "--animate", str(files / "afile" / "d.gif")],
    ):
        assert main(argv) == 2, argv
        _one_error_line(capsys.readouterr().err, [])


# ---------------------------------------------------------------------- exports
def test_export_write_error_names_the_users_path(tmp_path, monkeypatch):
    """mkstemp's error (a folder one may not write) names the export, not the temporary file."""
    import tempfile

    from terrapath.path.export import save_path

    def refuse(*args, dir=None, prefix="", **kwargs):
        raise PermissionError(13, "Permission denied", os.path.join(dir, prefix + "k3j2h1"))

    monkeypatch.setattr(tempfile, "mkstemp", refuse)
    target = tmp_path / "ro" / "path.csv"
    with pytest.raises(PermissionError) as info:
        save_path(tp.Path.from_xy([[0.0, 0.0], [1.0, 1.0]]), target)
    assert info.value.filename == str(target) and info.value.errno == 13
    assert "k3j2h1" not in str(info.value)


def test_export_into_a_file_as_folder_names_it(tmp_path):
    from terrapath.path.export import save_path

    (tmp_path / "afile").write_text("x")
    target = tmp_path / "afile" / "sub" / "path.json"
    with pytest.raises(NotADirectoryError, match="is a file, not a folder") as info:
        save_path(tp.Path.from_xy([[0.0, 0.0], [1.0, 1.0]]), target)
    assert info.value.filename == str(target)


def test_output_folder_one_may_not_write_is_refused_up_front(tmp_path, monkeypatch, capsys):
    """The CLI asks the system (os.access) before planning, and names the user's path."""
    ro = tmp_path / "ro"
    ro.mkdir()
    real = os.access
    monkeypatch.setattr(os, "access", lambda p, mode: False if Path(p) == ro else real(p, mode))
    for argv in (
        ["plan", "seed-field", "--out", str(ro / "p.csv")],
        ["plan", "seed-field", "--plot", str(ro / "sub" / "p.png")],
        ["drive", "seed-field", "--log", str(ro / "d.jsonl")],
        ["demo", "--out", str(ro)],
    ):
        assert main(argv) == 2, argv
        _one_error_line(capsys.readouterr().err, [str(ro), "cannot write"])


@pytest.mark.skipif(os.geteuid() == 0, reason="root may write into any folder")
def test_out_into_a_read_only_folder_is_one_line_naming_it(tmp_path, capsys):
    ro = tmp_path / "ro"
    ro.mkdir()
    ro.chmod(0o555)
    try:
        assert main(["plan", "seed-field", "--out", str(ro / "p.csv")]) == 2
        _one_error_line(capsys.readouterr().err, ["--out", str(ro / "p.csv")])
    finally:
        ro.chmod(0o755)


def test_exports_plots_and_logs_get_the_mode_of_open(tmp_path, capsys):
    """0666 less the umask for every file written (0644 under umask 022), never mkstemp's 0600."""
    from terrapath.path.export import save_path

    old = os.umask(0o022)
    try:
        paths = [tmp_path / f"p.{ext}" for ext in ("csv", "geojson", "json")]
        png = tmp_path / "p.png"
        code = main(["plan", "u-turn", "--out", str(paths[0]), "--plot", str(png)])
        assert code == 0, capsys.readouterr().err
        path = tp.Path.from_xy([[0.0, 0.0], [1.0, 1.0]])
        for p in paths[1:]:
            save_path(path, p)
        for p in [*paths, png]:
            assert stat.S_IMODE(p.stat().st_mode) == 0o644, p
        os.umask(0o027)
        save_path(path, tmp_path / "q.csv")
        assert stat.S_IMODE((tmp_path / "q.csv").stat().st_mode) == 0o640
    finally:
        os.umask(old)
    assert not list(tmp_path.glob(".p.*"))  # no temporary file left behind


# ---------------------------------------------------------------------- --inflate for drive/compare
@pytest.fixture(scope="module")
def gap_map(tmp_path_factory) -> Path:
    """30 x 21 m at 1 m cells: a wall across x = 15 with a 3 m gap (free y in [9, 12))."""
    cost = np.ones((21, 30))
    cost[:, 15] = np.inf
    cost[9:12, 15] = 1.0
    path = tmp_path_factory.mktemp("gap") / "gap.npy"
    np.save(path, cost)
    return path


GAP_QUERY = ["--start", "3.5", "10.5", "--goal", "26.5", "10.5"]


def test_plan_and_compare_inflate_close_the_gap_alike(gap_map, capsys):
    """A 2 m radius closes the 3 m gap for every method: plan and compare agree."""
    assert main(["plan", str(gap_map), *GAP_QUERY]) == 0
    assert main(["plan", str(gap_map), *GAP_QUERY, "--inflate", "2"]) == 1
    capsys.readouterr()
    assert main(["compare", str(gap_map), *GAP_QUERY, "--methods", "astar", "--runs", "1"]) == 0
    capsys.readouterr()
    both = ["--methods", "astar,theta-star", "--runs", "1"]
    code = main(["compare", str(gap_map), *GAP_QUERY, *both, "--inflate", "2"])
    out = capsys.readouterr().out
    assert code == 1, out
    assert "no_path" in out and "inflated by 2 m (--inflate)" in out


def test_drive_inflate_sets_the_planning_radius(gap_map, tmp_path, capsys):
    """drive --inflate M: the planning map is inflated by M plus the tracking margin, for every
    method (plan's meaning, with the drive's safety margin on top)."""
    log = tmp_path / "d.jsonl"
    code = main(["drive", str(gap_map), *GAP_QUERY, "--log", str(log)])
    assert code == 0, capsys.readouterr()
    header = json.loads(log.read_text().splitlines()[0])
    assert header["options"]["replan"]["inflate_m"] is None
    capsys.readouterr()
    code = main(["drive", str(gap_map), *GAP_QUERY, "--inflate", "2", "--log", str(log)])
    out = capsys.readouterr().out
    assert code == 1 and not out.startswith("reached"), out
    header = json.loads(log.read_text().splitlines()[0])
    assert header["options"]["replan"]["inflate_m"] == 2.0


def test_drive_inflate_radius_in_the_session(gap_map):
    """The session's planning radius: inflate_m replaces the vehicle's part, the margin stays."""
    from terrapath.drive.options import ReplanOptions
    from terrapath.drive.session import DriveSession, resolve_setup

    grid = tp.load_map(gap_map)
    scn = tp.scenarios.from_map(grid, start=(3.5, 10.5), goal=(26.5, 10.5))
    for method, given, vehicle_part in (
        ("astar", None, scn.vehicle.inscribed_radius_m),
        ("astar", 0.1, 0.1),
        ("hybrid-astar", None, 0.0),
        ("hybrid-astar", 0.6, 0.6),
    ):
        setup = resolve_setup(
            scn, "full", 0, method, {"replan": {"inflate_m": given}}, None, {"threaded": False}
        )
        session = DriveSession.from_setup(setup)
        margin = setup.replan.safety_margin_m
        assert session.planning.radius_m == pytest.approx(margin + vehicle_part), method
    with pytest.raises(tp.InvalidParameter, match="inflate_m"):
        ReplanOptions(inflate_m=-1.0)


# ---------------------------------------------------------------------- --vehicle on elevation
def test_with_vehicle_derives_the_terrain_cost_for_the_vehicle():
    scn = tp.load_scenario("hill-field")
    same = scn.with_vehicle(scn.vehicle)
    np.testing.assert_array_equal(same.grid.cost, scn.grid.cost)
    stiff = scn.with_vehicle(tp.Vehicle(max_pitch_deg=8.0, max_roll_deg=8.0))
    assert stiff.vehicle.max_pitch_deg == 8.0
    lethal, lethal0 = stiff.grid.lethal, scn.grid.lethal
    assert lethal.sum() > lethal0.sum() and not (lethal0 & ~lethal).any()  # only more
    assert np.array_equal(np.isinf(stiff.terrain), lethal)  # no obstacles on hill-field
    # a lower pitch limit alone (roll unchanged) still makes cells lethal
    pitch = scn.with_vehicle(tp.Vehicle(max_pitch_deg=10.0))
    assert pitch.grid.lethal.sum() > lethal0.sum()
    with pytest.raises(tp.InvalidParameter, match="vehicle: must be a Vehicle"):
        scn.with_vehicle("car")  # type: ignore[arg-type]


def test_with_vehicle_keeps_the_obstacles_and_their_fields():
    data = {
        "map": {"size_m": [40, 30], "resolution_m": 1.0},
        "elevation": {
            "features": [{"kind": "hill", "center": [20, 15], "height_m": 4.0, "radius_m": 10.0}]
        },
        "obstacles": [{"shape": "rectangle", "center": [8, 8], "size": 2, "ratio": 1}],
        "start": {"x": 2, "y": 2},
        "goal": {"x": 37, "y": 27},
    }
    scn = tp.scenarios.scenario_from_dict(data)
    other = scn.with_vehicle(tp.Vehicle(max_pitch_deg=5.0, max_roll_deg=5.0))
    np.testing.assert_array_equal(other.field_cost, scn.field_cost)
    obstacle = np.isinf(scn.grid.cost) & ~np.isinf(scn.terrain)
    assert obstacle.any() and np.isinf(other.grid.cost[obstacle]).all()
    free = ~other.grid.lethal
    np.testing.assert_allclose(other.grid.cost[free], other.terrain[free] + other.field_cost[free])
    # no elevation: only the vehicle changes
    flat = tp.load_scenario("seed-field")
    car = flat.with_vehicle(tp.vehicle_preset("car"))
    assert car.vehicle == tp.vehicle_preset("car") and car.grid is flat.grid


def test_cli_vehicle_on_hill_field_plans_on_its_own_terrain_cost(tmp_path, capsys):
    """--vehicle with lower slope limits: more lethal cells, a costlier path than the quad's."""
    import terrapath.cli as cli

    stiff = tmp_path / "stiff.yaml"
    stiff.write_text("preset: quad-bike\nmax_pitch_deg: 8\nmax_roll_deg: 8\n")
    parser = _build_parser()
    quad = cli._target(parser.parse_args(["plan", "hill-field"]))
    mine = cli._target(parser.parse_args(["plan", "hill-field", "--vehicle", str(stiff)]))
    assert mine.vehicle.max_pitch_deg == 8.0
    assert mine.grid.lethal.sum() > quad.grid.lethal.sum()
    costs = []
    for extra in ([], ["--vehicle", str(stiff)]):
        out = tmp_path / "p.json"
        assert main(["plan", "hill-field", "--out", str(out), *extra]) == 0
        costs.append(json.loads(out.read_text())["cost"])
    capsys.readouterr()
    assert costs[1] > costs[0] * 1.001


def test_run_demo_refuses_a_file_as_its_folder_before_any_work(tmp_path):
    from terrapath.demo import run_demo

    (tmp_path / "afile").write_text("x")
    for out in (tmp_path / "afile", tmp_path / "afile" / "sub"):
        with pytest.raises(tp.InvalidParameter, match=r"out_dir: .*afile.* is a file"):
            run_demo(out)
