"""The web view's application: :func:`create_app` (FastAPI) and :func:`serve` (uvicorn).

Routes (the OpenAPI schema is at ``/openapi.json``; FastAPI's ``/docs`` page is off because it
loads Swagger UI from a CDN, and the page must work with nothing fetched from outside):

* ``GET /``: the page (``static/index.html`` with plain JS and CSS, shipped in the wheel);
* ``GET /api/scenarios``: the names the server may read, and its default;
* ``GET /api/map?scenario=NAME``: what the page draws of a scenario or map;
* ``GET /api/methods``: the registry's methods with their options (``config.describe_options``);
* ``POST /api/plan``, ``POST /api/compare``: plan one method, or compare several;
* ``POST /api/maps?filename=NAME``: upload a map or scenario file (the raw bytes as the body);
* ``WS /ws/api``: plan and compare over one kept-open connection (what the page uses);
* ``WS /ws/drive``: the live drive (:mod:`.live`).

Errors answer 4xx with ``{"error": "<one line>"}``: 400 for every ``TerrapathError`` (the
message of the Python API) and for malformed JSON, 422 for a body of the wrong shape, 413 for a
body over the upload limit, 403 for a foreign ``Origin`` (POST and WebSocket) or, on a loopback
bind, a ``Host`` that is not a loopback name (DNS rebinding). Never a traceback.
"""

import asyncio
import contextlib
import dataclasses
import json
import math
import sys
import threading
import time
from collections.abc import Awaitable, Callable, MutableMapping
from importlib import resources
from typing import Any
from urllib.parse import urlsplit

from ..config import option, validate_options
from ..errors import InvalidParameter, TerrapathError
from .sources import Sources

__all__ = ["LOOPBACK_HOSTS", "ServeOptions", "ServerThread", "create_app", "serve"]

#: Host names that are this machine only.
LOOPBACK_HOSTS = ("127.0.0.1", "localhost", "::1")

Scope = MutableMapping[str, Any]
Message = MutableMapping[str, Any]
Receive = Callable[[], Awaitable[Message]]
Send = Callable[[Message], Awaitable[None]]


@dataclasses.dataclass(frozen=True)
class ServeOptions:
    """Options of ``terrapath serve``.

    Attributes
    ----------
    host : str
        Address to listen on; only ``127.0.0.1`` (this machine) unless told otherwise.
    port : int
        TCP port.
    max_upload_bytes : int
        Largest request body (an upload, or a plan request with its map inline), bytes.
    max_drives : int
        Live drives at once (each runs a simulator thread).
    """

    host: str = option("127.0.0.1")
    port: int = option(8765, ge=0, le=65535)
    max_upload_bytes: int = option(8 * 2**20, ge=1024)
    max_drives: int = option(4, ge=1)

    def __post_init__(self) -> None:
        validate_options(self)


def _clean(obj: Any) -> Any:
    """JSON-ready: non-finite floats become None (JSON has no inf or NaN)."""
    if isinstance(obj, float):
        return obj if math.isfinite(obj) else None
    if isinstance(obj, dict):
        return {k: _clean(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_clean(v) for v in obj]
    return obj


def _dumps(obj: Any) -> str:
    return json.dumps(_clean(obj), separators=(",", ":"))


def _header(scope: Scope, name: bytes) -> str | None:
    for key, value in scope.get("headers", ()):
        if key == name:
            return str(value.decode("latin-1"))
    return None


class _Guard:
    """ASGI middleware: the Host check, the Origin check and the body size limit."""

    def __init__(self, app: Any, options: ServeOptions) -> None:
        self.app = app
        self.limit = options.max_upload_bytes
        self.check_host = options.host in LOOPBACK_HOSTS

    async def _refuse(self, scope: Scope, send: Send, status: int, message: str) -> None:
        if scope["type"] == "websocket":
            await send({"type": "websocket.close", "code": 1008, "reason": message[:120]})
            return
        body = _dumps({"error": message}).encode()
        await send(
            {
                "type": "http.response.start",
                "status": status,
                "headers": [
                    (b"content-type", b"application/json"),
                    (b"content-length", str(len(body)).encode()),
                ],
            }
        )
        await send({"type": "http.response.body", "body": body})

    async def __call__(self, scope: Scope, receive: Receive, send: Send) -> None:
        if scope["type"] not in ("http", "websocket"):
            await self.app(scope, receive, send)
            return
        host = _header(scope, b"host") or ""
        hostname = urlsplit(f"//{host}").hostname or ""
        if self.check_host and hostname not in LOOPBACK_HOSTS:
            await self._refuse(
                scope,
                send,
                403,
                f"Host: {host!r} is not this machine; expected one of {', '.join(LOOPBACK_HOSTS)}",
            )
            return
        unsafe = scope["type"] == "websocket" or scope.get("method") not in (
            "GET",
            "HEAD",
            "OPTIONS",
        )
        origin = _header(scope, b"origin")
        if unsafe and origin is not None:
            scheme = "https" if scope.get("scheme") in ("https", "wss") else "http"
            if origin != f"{scheme}://{host}":
                await self._refuse(
                    scope, send, 403, f"Origin: {origin!r} is foreign; expected {scheme}://{host}"
                )
                return
        if scope["type"] == "http" and scope.get("method") == "POST":
            declared = _header(scope, b"content-length")
            if declared is not None and declared.isdigit() and int(declared) > self.limit:
                await self._refuse(scope, send, 413, self._too_big(int(declared)))
                return
            chunks, size = [], 0
            while True:
                msg = await receive()
                if msg["type"] != "http.request":
                    break
                chunk = msg.get("body", b"")
                size += len(chunk)
                if size > self.limit:
                    await self._refuse(scope, send, 413, self._too_big(size))
                    return
                chunks.append(chunk)
                if not msg.get("more_body", False):
                    break
            body = b"".join(chunks)
            sent = False

            async def replay() -> Message:
                nonlocal sent
                if not sent:
                    sent = True
                    return {"type": "http.request", "body": body, "more_body": False}
                return await receive()

            await self.app(scope, replay, send)
            return
        await self.app(scope, receive, send)

    def _too_big(self, size: int) -> str:
        return (
            f"request body: {size} bytes or more; expected at most {self.limit} bytes "
            "(terrapath serve's upload limit)"
        )


def static_dir() -> Any:
    """The folder of the page's files (package data)."""
    return resources.files(__package__).joinpath("static")


def _validation_message(exc: Any) -> tuple[int, str]:
    errors = exc.errors()
    if any(e.get("type") == "json_invalid" for e in errors):
        e = next(e for e in errors if e.get("type") == "json_invalid")
        ctx = e.get("ctx") or {}
        return 400, f"request body: invalid JSON ({ctx.get('error', e.get('msg'))})"
    parts = []
    for e in errors[:3]:
        loc = [str(p) for p in e.get("loc", ()) if p != "body"]
        where = ".".join(loc) or "request body"
        got = e.get("input")
        shown = "" if isinstance(got, (dict, list)) or got is None else f", got {got!r}"
        parts.append(f"{where}: {e.get('msg', 'invalid')}{shown}")
    more = f" (and {len(errors) - 3} more)" if len(errors) > 3 else ""
    return 422, "; ".join(parts) + more


def create_app(
    source: str | None = None,
    *,
    options: ServeOptions | None = None,
    live: Any = None,
) -> Any:
    """The FastAPI application of ``terrapath serve``.

    Parameters
    ----------
    source : str, optional
        A built-in scenario, or the scenario / map file given on the command line: the page's
        default and, with the built-ins, the only files the server reads.
    options : ServeOptions, optional
    live : LiveOptions, optional
        The live drives' options (speed-up, time step).

    Raises
    ------
    ImportError
        Without the ``web`` extra (``pip install "terrapath[web]"``).
    TerrapathError
        A ``source`` that cannot be loaded.
    """
    from fastapi import Body, FastAPI, Query, Request, WebSocket, WebSocketDisconnect
    from fastapi.exceptions import RequestValidationError
    from fastapi.responses import FileResponse, JSONResponse
    from fastapi.staticfiles import StaticFiles
    from starlette.exceptions import HTTPException

    from .live import LiveDrive, LiveOptions
    from .planning import (
        CompareRequest,
        PlanRequest,
        compare_payload,
        methods_payload,
        plan_payload,
    )
    from .sources import map_payload, scenario_for_query

    opts = options or ServeOptions()
    live_opts = live or LiveOptions()
    sources = Sources(source)
    app = FastAPI(
        title="terrapath serve",
        summary="Plan paths for car-like vehicles over terrain-cost maps, and watch them driven.",
        version=_version(),
        docs_url=None,
        redoc_url=None,
    )
    app.state.sources = sources
    app.state.options = opts
    app.state.drives = set()
    app.state.methods = None

    def err(status: int, message: str) -> Any:
        return JSONResponse({"error": message}, status_code=status)

    @app.exception_handler(TerrapathError)
    async def _terrapath_error(request: Request, exc: TerrapathError) -> Any:
        return err(400, str(exc))

    @app.exception_handler(RequestValidationError)
    async def _bad_request(request: Request, exc: RequestValidationError) -> Any:
        return err(*_validation_message(exc))

    @app.exception_handler(HTTPException)
    async def _http_error(request: Request, exc: HTTPException) -> Any:
        return err(exc.status_code, str(exc.detail))

    @app.exception_handler(Exception)
    async def _internal(request: Request, exc: Exception) -> Any:
        return err(500, f"internal error: {type(exc).__name__}: {exc}".splitlines()[0])

    static = static_dir()
    app.mount("/static", StaticFiles(directory=str(static)), name="static")

    @app.get("/", include_in_schema=False)
    def index() -> Any:
        return FileResponse(str(static.joinpath("index.html")), media_type="text/html")

    @app.get("/api/scenarios", summary="The scenarios and maps the server may read")
    def scenarios() -> dict[str, Any]:
        kinds = {n: "builtin" for n in sources.builtin}
        return {
            "default": sources.default,
            "scenarios": [
                {
                    "name": n,
                    "kind": kinds.get(n, "cli" if n == sources.cli_name else "upload"),
                }
                for n in sources.names()
            ],
        }

    @app.get("/api/map", summary="What the page draws of a scenario or map")
    def get_map(scenario: str = Query(..., description="a name from /api/scenarios")) -> Any:
        return _clean(map_payload(scenario, sources.load(scenario)))

    @app.get("/api/methods", summary="The planning methods and their options")
    def methods() -> Any:
        if app.state.methods is None:
            app.state.methods = _clean(methods_payload())
        return app.state.methods

    @app.post("/api/plan", summary="Plan one path; the summary and the path as GeoJSON")
    def plan(req: PlanRequest) -> Any:
        return _clean(plan_payload(sources, req))

    @app.post("/api/compare", summary="Plan with several methods; a row and a path each")
    def compare(req: CompareRequest) -> Any:
        return _clean(compare_payload(sources, req))

    @app.post("/api/maps", summary="Upload a map or scenario file (the raw bytes as the body)")
    def upload(
        filename: str = Query(..., description="the file's name; its suffix picks the loader"),
        data: bytes = Body(..., media_type="application/octet-stream"),
    ) -> Any:
        name = sources.add_upload(filename, data)
        return {"name": name}

    def rpc(text: str) -> str:
        """One request of ``/ws/api``: ``{"id", "op": "plan" | "compare", "body"}`` answered
        ``{"id", "ok": true, "result"}`` or ``{"id", "ok": false, "status", "error"}``."""
        from pydantic import ValidationError

        rid: Any = None
        try:
            msg = json.loads(text)
            if not isinstance(msg, dict):
                raise InvalidParameter(f"message: must be a JSON object, got {type(msg).__name__}")
            rid, op = msg.get("id"), msg.get("op")
            body = msg.get("body", {})
            if op == "plan":
                result = plan_payload(sources, PlanRequest.model_validate(body))
            elif op == "compare":
                result = compare_payload(sources, CompareRequest.model_validate(body))
            else:
                raise InvalidParameter(f"op: unknown operation {op!r}; expected plan or compare")
            return _dumps({"id": rid, "ok": True, "result": result})
        except json.JSONDecodeError as exc:
            status, error = 400, f"message: invalid JSON ({exc.msg})"
        except ValidationError as exc:
            status, error = _validation_message(exc)
        except TerrapathError as exc:
            status, error = 400, str(exc)
        except Exception as exc:  # one line, as the HTTP routes answer
            status, error = 500, f"internal error: {type(exc).__name__}: {exc}".splitlines()[0]
        return _dumps({"id": rid, "ok": False, "status": status, "error": error})

    @app.websocket("/ws/api")
    async def api_socket(ws: WebSocket) -> None:
        """``POST /api/plan`` and ``/api/compare`` over one kept-open connection (the page's:
        a message costs the browser less than an HTTP request)."""
        await ws.accept()
        with contextlib.suppress(WebSocketDisconnect):
            while True:
                text = await ws.receive_text()
                await ws.send_text(await asyncio.to_thread(rpc, text))

    @app.websocket("/ws/drive")
    async def drive_socket(ws: WebSocket) -> None:
        await ws.accept()
        loop = asyncio.get_running_loop()
        out: asyncio.Queue[dict[str, Any]] = asyncio.Queue()
        current: list[LiveDrive] = []

        def emit(msg: dict[str, Any]) -> None:
            with contextlib.suppress(RuntimeError):  # the loop closed: the socket is gone
                loop.call_soon_threadsafe(out.put_nowait, msg)

        async def sender() -> None:
            while True:
                first = await out.get()
                batch = [first]
                while not out.empty():
                    batch.append(out.get_nowait())
                await ws.send_text(_dumps({"type": "batch", "messages": _merge(batch)}))

        async def stop_current() -> None:
            while current:
                d = current.pop()
                app.state.drives.discard(d)
                await asyncio.to_thread(d.stop)

        task = asyncio.create_task(sender())
        try:
            while True:
                text = await ws.receive_text()
                try:
                    msg = json.loads(text)
                    if not isinstance(msg, dict):
                        raise InvalidParameter(
                            f"message: must be a JSON object, got {type(msg).__name__}"
                        )
                except json.JSONDecodeError as exc:
                    emit({"type": "error", "message": f"message: invalid JSON ({exc.msg})"})
                    continue
                except TerrapathError as exc:
                    emit({"type": "error", "message": str(exc)})
                    continue
                if msg.get("type") == "start":
                    await stop_current()
                    if len(app.state.drives) >= opts.max_drives:
                        emit(
                            {
                                "type": "error",
                                "message": f"drive: {opts.max_drives} live drives already run; "
                                "expected at most that many (stop one first)",
                            }
                        )
                        continue
                    try:
                        d = await asyncio.to_thread(_new_drive, msg, emit)
                    except TerrapathError as exc:
                        emit({"type": "error", "message": str(exc)})
                        continue
                    current.append(d)
                    app.state.drives.add(d)
                    emit({"type": "started", "scenario": msg.get("scenario")})
                    d.start()
                elif current:
                    current[-1].command(msg)
                else:
                    emit({"type": "error", "message": "drive: no drive runs; send start first"})
        except WebSocketDisconnect:
            pass
        finally:
            await stop_current()
            task.cancel()

    def _new_drive(msg: dict[str, Any], emit: Callable[[dict[str, Any]], None]) -> LiveDrive:
        name = msg.get("scenario") or sources.default
        scn = scenario_for_query(
            sources.load(name), msg.get("start"), msg.get("goal"), msg.get("heading_deg")
        )
        speedup = msg.get("speedup", live_opts.speedup)
        try:
            lo = dataclasses.replace(live_opts, speedup=float(speedup))
        except (TypeError, ValueError):
            raise InvalidParameter(f"speedup: must be a number > 0, got {speedup!r}") from None
        return LiveDrive(
            scn,
            emit,
            method=msg.get("method") or None,
            replanner=msg.get("replanner") or None,
            options=lo,
        )

    app.add_middleware(_Guard, options=opts)
    return app


def _merge(batch: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """Messages in order, each run of frames merged into its last one with every sample of
    the run in ``trace`` (``[t, v, cte]``): the page draws the newest pose and plots them all."""
    out: list[dict[str, Any]] = []
    for msg in batch:
        if msg.get("type") == "frame":
            sample = [msg["t"], msg["v"], msg["cte"]]
            if out and out[-1].get("type") == "frame":
                trace = out[-1]["trace"]
                out[-1] = {**msg, "trace": [*trace, sample]}
                continue
            msg = {**msg, "trace": [sample]}
        out.append(msg)
    return out


def _version() -> str:
    from .. import __version__

    return str(__version__)


class ServerThread:
    """A uvicorn server of ``app`` in a background thread (the tests' and benchmarks').

    ``with ServerThread(app, port=0) as srv: srv.url`` -- the port is chosen free when 0.
    """

    def __init__(self, app: Any, host: str = "127.0.0.1", port: int = 0) -> None:
        import socket

        import uvicorn

        if port == 0:
            with socket.socket() as s:
                s.bind((host, 0))
                port = int(s.getsockname()[1])
        self.host, self.port = host, port
        config = uvicorn.Config(app, host=host, port=port, log_level="warning", lifespan="off")
        self.server = uvicorn.Server(config)
        self.thread = threading.Thread(target=self.server.run, name="terrapath-serve", daemon=True)

    @property
    def url(self) -> str:
        return f"http://{self.host}:{self.port}"

    def start(self, timeout_s: float = 10.0) -> "ServerThread":
        self.thread.start()
        t0 = time.perf_counter()
        while not self.server.started:
            if not self.thread.is_alive() or time.perf_counter() - t0 > timeout_s:
                raise RuntimeError(f"terrapath serve: the server did not start on {self.url}")
            time.sleep(0.02)
        return self

    def stop(self, timeout_s: float = 10.0) -> None:
        self.server.should_exit = True
        self.thread.join(timeout_s)

    def __enter__(self) -> "ServerThread":
        return self.start()

    def __exit__(self, *exc: object) -> None:
        self.stop()


def serve(
    source: str | None = None,
    *,
    host: str = "127.0.0.1",
    port: int = 8765,
    open_browser: bool = False,
    warm: bool = True,
) -> None:
    """Run ``terrapath serve`` until interrupted: print the address, warn about a bind beyond
    this machine, warm the default scenario's kernels in the background, open a browser tab
    if asked."""
    import uvicorn

    opts = ServeOptions(host=host, port=port)
    app = create_app(source, options=opts)
    url = f"http://{'[' + host + ']' if ':' in host else host}:{port}/"
    if host not in LOOPBACK_HOSTS:
        print(
            f"terrapath: warning: listening on {host}, beyond this machine: anyone who can reach "
            f"it can plan and drive here (the default is 127.0.0.1)",
            file=sys.stderr,
        )
    print(f"terrapath serve: {url} (Ctrl+C stops it)", flush=True)
    if warm:
        threading.Thread(target=_warm, args=(app,), daemon=True).start()
    if open_browser:
        import webbrowser

        threading.Timer(1.0, webbrowser.open, args=(url,)).start()
    uvicorn.run(app, host=host, port=port, log_level="warning")


def _warm(app: Any) -> None:
    """Compile (or load) the default scenario's kernels before the first click."""
    with contextlib.suppress(Exception):
        from ..drive.warmup import warm_up

        sources = app.state.sources
        scn = sources.load(sources.default)
        warm_up(scn.planner.method, drive=True, terrain="elevation" in scn.grid.layers)
