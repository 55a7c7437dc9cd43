"""The HTTP API's requests and answers: plan, compare, the method list, results as GeoJSON.

The request bodies are pydantic models (pydantic is a core dependency) so that FastAPI
documents them in its OpenAPI schema; their values are checked by terrapath itself
(``plan_scenario``, the registry, the options classes), so that a bad request gets the same
one-line message as the Python API.
"""

from __future__ import annotations

import dataclasses
import math
import time
from typing import Any, Literal

from pydantic import BaseModel, ConfigDict, Field

from ..config import describe_options, spec_of
from ..errors import InvalidParameter
from .sources import Sources, scenario_for_query

__all__ = [
    "CompareRequest",
    "PlanRequest",
    "UploadModel",
    "compare_payload",
    "geojson",
    "methods_payload",
    "plan_payload",
]


class UploadModel(BaseModel):
    """A map or scenario file sent inline (base64) with a request."""

    model_config = ConfigDict(extra="forbid")
    filename: str = Field(description="the file's name; its suffix picks the loader")
    data_base64: str = Field(description="the file's bytes, base64")


class _Query(BaseModel):
    model_config = ConfigDict(extra="forbid")
    scenario: str | None = Field(
        None, description="a name from GET /api/scenarios (default: the server's default)"
    )
    upload: UploadModel | None = Field(None, description="a map or scenario file, inline")
    start: list[float] | None = Field(None, description="[x, y] metres (default: the scenario's)")
    goal: list[float] | None = Field(None, description="[x, y] metres (default: the scenario's)")
    heading_deg: float | None = Field(None, description="start heading, degrees CCW from east")
    objective: Literal["cost", "time"] = "cost"


class PlanRequest(_Query):
    """``POST /api/plan``: one method with its options."""

    method: str | None = Field(None, description="a name from GET /api/methods")
    options: dict[str, Any] = Field(default_factory=dict, description="the method's options")


class CompareRequest(_Query):
    """``POST /api/compare``: several methods, each with its default options."""

    methods: list[str] = Field(description="names from GET /api/methods", min_length=1)


def _num(v: float) -> float | None:
    return float(v) if math.isfinite(v) else None


def geojson(path: Any, crs: str | None, properties: dict[str, Any]) -> dict[str, Any]:
    """A path as ``--out x.geojson`` writes it (:func:`terrapath.path.export.path_geojson`:
    WGS84 longitude/latitude for a map with a CRS, else the map's metres)."""
    from ..path.export import path_geojson

    return path_geojson(path, crs, properties)


def summary(res: Any) -> dict[str, Any]:
    """The comparison row of a result: status, planner time, length, cost, drive time."""
    return {
        "method": res.method,
        "status": res.status.value,
        "cost": _num(res.cost),
        "length_m": _num(res.length),
        "elapsed_s": float(res.elapsed_s),
        "expansions": int(res.expansions),
        "drive_time_s": _num(res.drive_time_s) if res.path is not None else None,
    }


def _scenario(sources: Sources, req: _Query) -> tuple[str, Any]:
    import base64
    import binascii

    if req.upload is not None:
        if req.scenario is not None:
            raise InvalidParameter("scenario: give a scenario name or an upload, not both")
        try:
            data = base64.b64decode(req.upload.data_base64, validate=True)
        except (binascii.Error, ValueError):
            raise InvalidParameter("upload.data_base64: must be base64 text") from None
        name = sources.add_upload(req.upload.filename, data)
    else:
        name = req.scenario if req.scenario is not None else sources.default
    scn = sources.load(name)
    return name, scenario_for_query(scn, req.start, req.goal, req.heading_deg)


def _result(res: Any, crs: str | None) -> dict[str, Any]:
    row = summary(res)
    return {
        **row,
        "path": None if res.path is None else geojson(res.path, crs, row),
    }


def plan_payload(sources: Sources, req: PlanRequest) -> dict[str, Any]:
    """Plan the request (``plan_scenario``: the inflated map unless the method checks the body)
    and answer the summary, the path as GeoJSON and the server's whole time."""
    from ..search.planner import plan_scenario
    from ..search.registry import get_method

    t0 = time.perf_counter()
    name, scn = _scenario(sources, req)
    method = req.method or scn.planner.method
    get_method(method)
    res = plan_scenario(scn, method, objective=req.objective, **dict(req.options))
    out = _result(res, scn.grid.crs)
    out.update(
        scenario=name,
        start=list(scn.start),
        goal=list(scn.goal),
        heading_deg=math.degrees(scn.heading),
        server_s=time.perf_counter() - t0,
    )
    return out


def compare_payload(sources: Sources, req: CompareRequest) -> dict[str, Any]:
    """``tp.compare_methods`` of the methods (one timed run each): a row and a path each."""
    from ..compare import compare_methods
    from ..search.registry import get_method

    t0 = time.perf_counter()
    name, scn = _scenario(sources, req)
    for m in req.methods:
        get_method(m)
    rows = compare_methods(scn, req.methods, runs=1, objective=req.objective)
    results = []
    for r in rows:
        item = _result(r.result, scn.grid.crs)
        item.update(label=r.label, time_ms=_num(r.time_ms))
        results.append(item)
    return {"scenario": name, "results": results, "server_s": time.perf_counter() - t0}


def _bound(v: float | None) -> float | None:
    return None if v is None or not math.isfinite(v) else float(v)


def method_options(cls: type) -> list[dict[str, Any]]:
    """``describe_options`` of an options class, with each field's bounds and choices."""
    specs = {f.name: spec_of(f) for f in dataclasses.fields(cls)}
    out = []
    for row in describe_options(cls):
        spec = specs.get(row.name)
        item = row._asdict()
        default = next(f.default for f in dataclasses.fields(cls) if f.name == row.name)
        item["value"] = (
            default if isinstance(default, (bool, int, float, str)) or default is None else None
        )
        if isinstance(item["value"], float) and not math.isfinite(item["value"]):
            item["value"] = None
        if default is dataclasses.MISSING:
            item["value"] = None
        item["min"] = _bound(spec.lo) if spec else None
        item["max"] = _bound(spec.hi) if spec else None
        item["choices"] = list(spec.choices) if spec else []
        item["optional"] = bool(spec.optional) if spec else True
        out.append(item)
    return out


def methods_payload() -> list[dict[str, Any]]:
    """Every registered method: its capabilities and its options (names, defaults, units,
    ranges)."""
    from ..search.registry import METHODS

    return [
        {
            "name": m.name,
            "summary": m.summary,
            "takes_heading": m.takes_heading,
            "checks_body": m.checks_body,
            "terrain": m.terrain,
            "objectives": list(m.objectives),
            "replanners": list(m.replanners),
            "default_replanner": m.default_replanner,
            "options_class": m.options_class().__name__,
            "options": method_options(m.options_class()),
        }
        for m in METHODS.values()
    ]
