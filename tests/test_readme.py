"""The README's Python example runs as written (with a map file made for it)."""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np

from terrapath.maps.grid import GridMap
from terrapath.maps.io import save_map

README = Path(__file__).resolve().parents[1] / "README.md"


def test_readme_python_example_runs(tmp_path, monkeypatch, capsys):
    blocks = re.findall(r"```python\n(.*?)```", README.read_text(encoding="utf-8"), re.S)
    assert blocks, "README has no Python example"
    cost = np.ones((40, 60))
    cost[10:30, 25] = np.inf
    save_map(GridMap(cost, resolution=0.5), tmp_path / "field.yaml")
    monkeypatch.chdir(tmp_path)
    exec(compile(blocks[0], str(README), "exec"), {"__name__": "readme"})
    out = capsys.readouterr().out
    assert "exact" in out and "reached" in out


def test_readme_vehicle_loop_example_runs(capsys):
    blocks = re.findall(r"```python\n(.*?)```", README.read_text(encoding="utf-8"), re.S)
    loop = [b for b in blocks if "DriveSession" in b]
    assert loop, "README has no DriveSession example"
    exec(compile(loop[0], str(README), "exec"), {"__name__": "readme"})
    assert capsys.readouterr().out.startswith("reached")
