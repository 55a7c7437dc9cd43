"""The HTTP API and the live-drive WebSocket of ``terrapath serve``, with FastAPI's test client.

Every endpoint, the bad inputs (unknown method, start off the map, malformed JSON, oversized
upload, foreign Origin), what the server may read, and the default bind (127.0.0.1 only).
"""

from __future__ import annotations

import base64
import io
import json
import math
import time
import warnings

import numpy as np
import pytest

pytest.importorskip("fastapi", reason="the web extra (pip install 'terrapath[web]') is missing")
pytest.importorskip("httpx", reason="FastAPI's test client needs httpx")

with warnings.catch_warnings():
    warnings.simplefilter("ignore")  # starlette's note on httpx's successor
    from fastapi.testclient import TestClient

import terrapath as tp
from terrapath.config import describe_options
from terrapath.search.planner import plan_scenario
from terrapath.web.app import LOOPBACK_HOSTS, ServeOptions, create_app

BASE = "http://127.0.0.1:8765"


@pytest.fixture(scope="module")
def client():
    app = create_app(options=ServeOptions(max_upload_bytes=64 * 1024))
    with TestClient(app, base_url=BASE) as c:
        yield c


def error_of(r, status):
    assert r.status_code == status, r.text
    body = r.json()
    assert set(body) == {"error"}
    msg = body["error"]
    assert "\n" not in msg and "Traceback" not in msg
    return msg


# ---------------------------------------------------------------------- the endpoints
def test_scenarios_lists_the_builtins(client):
    r = client.get("/api/scenarios")
    assert r.status_code == 200
    data = r.json()
    names = [s["name"] for s in data["scenarios"]]
    assert data["default"] == "seed-field"
    assert set(tp.scenarios.builtin_scenarios()) <= set(names)


def test_methods_come_from_the_registry_with_their_options(client):
    data = client.get("/api/methods").json()
    assert [m["name"] for m in data] == tp.available_methods()
    for m in data:
        cls = tp.get_method(m["name"]).options_class()
        rows = describe_options(cls)
        assert [o["name"] for o in m["options"]] == [r.name for r in rows]
        assert [o["default"] for o in m["options"]] == [r.default for r in rows]
        assert [o["unit"] for o in m["options"]] == [r.unit for r in rows]
    astar = data[0]
    hw = next(o for o in astar["options"] if o["name"] == "heuristic_weight")
    assert hw["min"] == 1.0 and hw["value"] == 1.0


def test_map_payload_decodes_to_the_grid(client):
    data = client.get("/api/map", params={"scenario": "seed-field"}).json()
    scn = tp.load_scenario("seed-field")
    cost = np.frombuffer(base64.b64decode(data["cost_u8"]), np.uint8).reshape(data["ny"], -1)
    assert cost.shape == scn.grid.shape
    assert np.array_equal(cost == 255, np.isinf(scn.grid.cost))
    assert data["start"] == list(scn.start) and data["goal"] == list(scn.goal)
    assert len(data["obstacles"]) == len(scn.obstacles)
    hill = client.get("/api/map", params={"scenario": "hill-field"}).json()
    assert hill["hillshade_u8"] is not None


def test_plan_answers_tp_plans_path_as_geojson(client):
    body = {"scenario": "seed-field", "start": [12, 10], "goal": [85, 88], "method": "theta-star"}
    r = client.post("/api/plan", json=body)
    assert r.status_code == 200, r.text
    data = r.json()
    scn = tp.load_scenario("seed-field")
    import dataclasses

    ref = plan_scenario(
        dataclasses.replace(scn, start=(12.0, 10.0), goal=(85.0, 88.0)), "theta-star"
    )
    assert data["status"] == ref.status.value
    assert data["cost"] == pytest.approx(ref.cost, rel=1e-9)
    xy = np.array(data["path"]["features"][0]["geometry"]["coordinates"])
    assert np.allclose(xy, ref.path.xy, atol=1e-3)
    props = data["path"]["features"][0]["properties"]
    assert props["method"] == "theta-star" and props["coordinates"].startswith("metres")
    assert data["drive_time_s"] == pytest.approx(ref.drive_time_s)
    assert 0 < data["elapsed_s"] <= data["server_s"]


def test_plan_with_options_and_objective(client):
    r = client.post(
        "/api/plan",
        json={"scenario": "seed-field", "method": "astar", "options": {"heuristic_weight": 2}},
    )
    assert r.status_code == 200 and r.json()["status"] in ("exact", "approximate")
    r = client.post("/api/plan", json={"scenario": "hill-field", "objective": "time"})
    assert r.status_code == 200, r.text


def test_compare_rows_and_paths(client):
    r = client.post(
        "/api/compare", json={"scenario": "seed-field", "methods": ["astar", "theta-star"]}
    )
    assert r.status_code == 200, r.text
    rows = r.json()["results"]
    assert [x["label"] for x in rows] == ["astar", "theta-star"]
    assert all(x["path"] is not None and x["status"] == "exact" for x in rows)
    assert rows[1]["cost"] <= rows[0]["cost"] + 1e-6  # any-angle is never worse here


def test_index_and_static_files_are_local(client):
    page = client.get("/")
    assert page.status_code == 200 and "text/html" in page.headers["content-type"]
    assert "http://" not in page.text and "https://" not in page.text  # no CDN
    js = client.get("/static/app.js")
    assert js.status_code == 200 and "__terrapath" in js.text
    assert "https://" not in js.text
    assert client.get("/static/style.css").status_code == 200
    spec = client.get("/openapi.json").json()
    assert {"/api/plan", "/api/scenarios", "/api/methods"} <= set(spec["paths"])
    assert client.get("/docs").status_code == 404  # Swagger UI would load from a CDN


# ---------------------------------------------------------------------- uploads
def _movingai(rows):
    head = f"type octile\nheight {len(rows)}\nwidth {len(rows[0])}\nmap\n"
    return (head + "\n".join(rows) + "\n").encode()


def test_upload_a_map_then_plan_on_it(client):
    rows = ["." * 20] * 8 + ["." * 9 + "@" * 2 + "." * 9] * 4 + ["." * 20] * 8
    r = client.post("/api/maps", params={"filename": "yard.map"}, content=_movingai(rows))
    assert r.status_code == 200, r.text
    name = r.json()["name"]
    assert name in [s["name"] for s in client.get("/api/scenarios").json()["scenarios"]]
    r = client.post(
        "/api/plan", json={"scenario": name, "start": [2.5, 10.5], "goal": [17.5, 10.5]}
    )
    assert r.status_code == 200 and r.json()["status"] == "exact"


def test_upload_inline_npz_and_scenario_yaml(client):
    buf = io.BytesIO()
    np.savez(buf, cost=np.ones((10, 12)), resolution=0.5)
    body = {
        "upload": {"filename": "f.npz", "data_base64": base64.b64encode(buf.getvalue()).decode()},
        "start": [0.6, 0.6],
        "goal": [5.2, 4.2],
    }
    r = client.post("/api/plan", json=body)
    assert r.status_code == 200, r.text
    yaml_text = "map: {size_m: [20, 20], resolution_m: 1.0, terrain: {uniform: 1}}\nstart: {x: 2, y: 2}\ngoal: {x: 18, y: 18}\n"
    r = client.post("/api/maps", params={"filename": "s.yaml"}, content=yaml_text.encode())
    assert r.status_code == 200, r.text


def test_upload_may_not_name_a_server_file(client):
    text = "map: {size_m: [20, 20], resolution_m: 1.0, terrain: {file: /etc/hostname}}\nstart: {x: 2, y: 2}\ngoal: {x: 18, y: 18}\n"
    msg = error_of(
        client.post("/api/maps", params={"filename": "s.yaml"}, content=text.encode()), 400
    )
    assert "map.terrain.file" in msg and "may not name a file" in msg
    ros = "image: /etc/passwd\nresolution: 0.05\norigin: [0, 0, 0]\n"
    msg = error_of(
        client.post("/api/maps", params={"filename": "m.yaml"}, content=ros.encode()), 400
    )
    assert "image" in msg


def test_oversized_and_unsupported_uploads(client):
    msg = error_of(
        client.post("/api/maps", params={"filename": "big.map"}, content=b"." * 70_000), 413
    )
    assert "65536" in msg and "upload limit" in msg
    msg = error_of(client.post("/api/maps", params={"filename": "x.exe"}, content=b"MZ"), 400)
    assert "unsupported upload" in msg and ".npz" in msg
    msg = error_of(client.post("/api/maps", params={"filename": "x.map"}, content=b"garbage"), 400)
    assert "x.map" in msg and "/tmp" not in msg


# ---------------------------------------------------------------------- bad requests
def test_unknown_method(client):
    msg = error_of(client.post("/api/plan", json={"method": "dijkstra-9000"}), 400)
    assert "dijkstra-9000" in msg and "astar" in msg


def test_start_off_the_map_and_in_an_obstacle(client):
    msg = error_of(client.post("/api/plan", json={"scenario": "seed-field", "start": [-5, 3]}), 400)
    assert msg.startswith("start:") and "outside the map" in msg
    msg = error_of(client.post("/api/plan", json={"scenario": "seed-field", "goal": [50, 50]}), 400)
    assert msg.startswith("goal:") and "lethal" in msg


def test_malformed_json_and_wrong_shapes(client):
    msg = error_of(
        client.post("/api/plan", content=b"{oops", headers={"content-type": "application/json"}),
        400,
    )
    assert "invalid JSON" in msg
    msg = error_of(client.post("/api/plan", json={"start": "here"}), 422)
    assert msg.startswith("start:") and "'here'" in msg
    msg = error_of(client.post("/api/plan", json={"methd": "astar"}), 422)
    assert "methd" in msg
    msg = error_of(client.post("/api/plan", json={"options": {"heuristic_weight": 0.5}}), 400)
    assert "heuristic_weight" in msg and "0.5" in msg


def test_no_path_on_disk_is_readable(client):
    for name in ("/etc/passwd", "../pyproject.toml", "seed-field.yaml"):
        msg = error_of(client.post("/api/plan", json={"scenario": name}), 400)
        assert "unknown scenario" in msg
        error_of(client.get("/api/map", params={"scenario": name}), 400)
    assert client.get("/static/../../cli.py").status_code == 404


def test_foreign_origin_and_host_are_refused(client):
    r = client.post("/api/plan", json={}, headers={"origin": "http://evil.example"})
    assert "foreign" in error_of(r, 403)
    r = client.post("/api/plan", json={}, headers={"origin": "null"})
    error_of(r, 403)
    ok = client.post("/api/plan", json={"scenario": "open-field"}, headers={"origin": BASE})
    assert ok.status_code == 200, ok.text
    # GET with another origin is harmless (no state changes) but a foreign Host is not: DNS
    # rebinding of a loopback server
    r = client.get("/api/scenarios", headers={"host": "evil.example:8765"})
    assert "not this machine" in error_of(r, 403)
    from starlette.websockets import WebSocketDisconnect

    with (
        pytest.raises(WebSocketDisconnect),
        client.websocket_connect(
            "ws://127.0.0.1:8765/ws/drive", headers={"origin": "http://evil.example"}
        ) as ws,
    ):
        ws.receive_text()


# ---------------------------------------------------------------------- the bind
def test_default_bind_is_loopback_only(monkeypatch, capsys):
    assert ServeOptions().host == "127.0.0.1" and "127.0.0.1" in LOOPBACK_HOSTS
    from terrapath.cli import _build_parser

    args = _build_parser().parse_args(["serve"])
    assert args.host == "127.0.0.1" and args.port == 8765
    import uvicorn

    calls = []
    monkeypatch.setattr(uvicorn, "run", lambda app, **kw: calls.append(kw))
    from terrapath.web.app import serve

    serve(None, warm=False)
    assert calls[-1]["host"] == "127.0.0.1"
    assert "warning" not in capsys.readouterr().err
    serve(None, host="0.0.0.0", warm=False)
    assert calls[-1]["host"] == "0.0.0.0"
    assert "warning: listening on 0.0.0.0" in capsys.readouterr().err


def test_cli_without_the_extra_names_the_install(monkeypatch, capsys):
    import importlib.util

    real = importlib.util.find_spec
    monkeypatch.setattr(
        importlib.util, "find_spec", lambda name, *a: None if name == "fastapi" else real(name, *a)
    )
    from terrapath.cli import main

    assert main(["serve"]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and 'pip install "terrapath[web]"' in err


def test_cli_bad_port_is_one_line(capsys):
    from terrapath.cli import main

    assert main(["serve", "--port", "70000"]) == 2
    err = capsys.readouterr().err.strip()
    assert "port" in err and "65535" in err and len(err.splitlines()) == 1


# ---------------------------------------------------------------------- the live drive
def _messages(ws, until, timeout_s):
    """Messages from the socket until ``until(msg)`` holds (bounded in wall time)."""
    t0 = time.perf_counter()
    seen = []
    while time.perf_counter() - t0 < timeout_s:
        for m in json.loads(ws.receive_text())["messages"]:
            seen.append(m)
            if until(m):
                return seen
    raise AssertionError(
        f"no such message within {timeout_s} s; got {[m['type'] for m in seen][-20:]}"
    )


def test_live_drive_dropped_obstacle_is_a_detection(client):
    with client.websocket_connect("ws://127.0.0.1:8765/ws/drive") as ws:
        ws.send_json({"type": "bogus"})
        assert (
            "send start first" in _messages(ws, lambda m: m["type"] == "error", 10)[-1]["message"]
        )
        ws.send_json({"type": "start", "scenario": "seed-field-hidden", "method": "nope"})
        assert "nope" in _messages(ws, lambda m: m["type"] == "error", 10)[-1]["message"]
        ws.send_json({"type": "start", "scenario": "seed-field-hidden", "speedup": 2})
        seen = _messages(ws, lambda m: m["type"] == "frame" and m["t"] >= 2.0, 30)
        path = next(m for m in seen if m["type"] == "path")["xy"]
        frame = seen[-1]
        # drop a disc on the path 8 m ahead of the vehicle
        xy = np.array(path)
        s = np.concatenate([[0], np.cumsum(np.hypot(*np.diff(xy, axis=0).T))])
        k = int(np.argmin(np.hypot(*(xy - frame["pose"][:2]).T)))
        c = [float(np.interp(s[k] + 8.0, s, xy[:, 0])), float(np.interp(s[k] + 8.0, s, xy[:, 1]))]
        ws.send_json({"type": "drop", "shape": "circle", "x": c[0], "y": c[1], "size": 1.5})
        seen = _messages(ws, lambda m: m["type"] == "path", 10)
        assert any(m["type"] == "dropped" for m in seen)
        assert any(m["type"] == "replan" and m["reason"] == "blocked" for m in seen)
        new = np.array(seen[-1]["xy"])
        assert np.hypot(new[:, 0] - c[0], new[:, 1] - c[1]).min() > 1.5
        ws.send_json({"type": "drop", "shape": "hexagon", "x": 1, "y": 1})
        assert "hexagon" in _messages(ws, lambda m: m["type"] == "error", 10)[-1]["message"]
        ws.send_json({"type": "pause"})
        _messages(ws, lambda m: m["type"] == "state" and m["paused"], 10)
        ws.send_json({"type": "stop"})
        end = _messages(ws, lambda m: m["type"] == "end", 10)[-1]
        assert end["outcome"] == "stopped"
        assert math.isfinite(frame["v"])


def test_live_drive_erase_and_goal_drag(client):
    with client.websocket_connect("ws://127.0.0.1:8765/ws/drive") as ws:
        ws.send_json({"type": "start", "scenario": "seed-field-hidden", "speedup": 10})
        _messages(ws, lambda m: m["type"] == "frame" and m["t"] >= 2.0, 30)
        ws.send_json({"type": "drop", "shape": "rectangle", "x": 30, "y": 20, "size": 2})
        _messages(ws, lambda m: m["type"] == "dropped", 10)
        ws.send_json({"type": "erase", "x": 30, "y": 20})
        assert _messages(ws, lambda m: m["type"] == "erased", 10)[-1]["kind"] == "dropped"
        ws.send_json({"type": "erase", "x": 30, "y": 27})  # the hidden disc of the scenario
        assert _messages(ws, lambda m: m["type"] == "erased", 10)[-1]["kind"] == "hidden"
        ws.send_json({"type": "erase", "x": 5, "y": 95})
        msg = _messages(ws, lambda m: m["type"] == "error", 10)[-1]["message"]
        assert "no dropped or hidden obstacle" in msg
        ws.send_json({"type": "goal", "x": 50, "y": 50})  # inside the central disc
        assert "known obstacle" in _messages(ws, lambda m: m["type"] == "error", 10)[-1]["message"]
        ws.send_json({"type": "goal", "x": 90, "y": 20})
        seen = _messages(ws, lambda m: m["type"] == "path", 10)
        assert any(m["type"] == "event" and m["kind"] == "goal-moved" for m in seen)
        assert np.allclose(seen[-1]["xy"][-1], (90, 20), atol=1.0)  # the new path ends there
        end = _messages(ws, lambda m: m["type"] == "end", 40)[-1]
        assert end["outcome"] == "reached", end
        assert end["t"] > 2.0


def test_plan_over_the_api_websocket(client):
    with client.websocket_connect("ws://127.0.0.1:8765/ws/api") as ws:
        ws.send_text(json.dumps({"id": 1, "op": "plan", "body": {"scenario": "seed-field"}}))
        ok = json.loads(ws.receive_text())
        http = client.post("/api/plan", json={"scenario": "seed-field"}).json()
        assert ok["id"] == 1 and ok["ok"] is True
        assert (
            ok["result"]["path"]["features"][0]["geometry"]
            == http["path"]["features"][0]["geometry"]
        )
        for body, status, needle in (
            ({"id": 2, "op": "plan", "body": {"method": "nope"}}, 400, "unknown method"),
            ({"id": 3, "op": "plan", "body": {"start": "x"}}, 422, "start:"),
            ({"id": 4, "op": "delete", "body": {}}, 400, "unknown operation"),
            ({"id": 5, "op": "compare", "body": {"methods": []}}, 422, "methods"),
        ):
            ws.send_text(json.dumps(body))
            bad = json.loads(ws.receive_text())
            assert bad["id"] == body["id"] and bad["ok"] is False and bad["status"] == status
            assert needle in bad["error"] and "\n" not in bad["error"]
        ws.send_text("{nope")
        assert "invalid JSON" in json.loads(ws.receive_text())["error"]
