"""The live drive of the web view: ``tp.drive``'s simulator stepped at real time x a speed-up.

:class:`LiveDrive` runs the simulator of :func:`terrapath.drive` (``drive.simulator._Drive``:
the true world, the sensor, the bicycle model and the collision check around a
:class:`~terrapath.DriveSession`) in a thread of its own. Every line of the simulator's time
step is the simulator's: the live drive hooks in only where the step records the vehicle's
state (``_Drive.record``, once per step) and where it senses (``_Drive.sense``):

* at each record it sends a frame (pose, speed, steering, cross-track error, moving
  obstacles), the paths adopted, the re-plans finished, the events and the known-map changes
  since the last frame; then it waits until the step is due on the wall clock (simulated time /
  speed-up since the last change of pace), or while paused, and takes the page's commands;
* an obstacle the user drops is added to the true world and handed to the session as a
  detection at the next step's sense (the same ``(cells, costs)`` a sensor reports), so the
  session's path checker sees it at once and re-plans; an erased obstacle (one dropped, or a
  hidden one) leaves the true world and its cells are reported free again;
* a goal dragged while driving starts a new session from the vehicle's pose and speed with
  the new goal (a session's goal is fixed: its planners and maps are built for it), whose known
  map is the old one's, with the true world, the remaining hidden obstacles and the moving
  obstacles (at their time) carried over.

Messages go to ``emit`` (a callable taking a JSON-ready dict) from the drive's thread.
"""

from __future__ import annotations

import dataclasses
import queue
import threading
import time
from collections.abc import Callable
from typing import TYPE_CHECKING, Any

import numpy as np

from ..config import option, validate_options
from ..drive.simulator import _Drive
from ..errors import InvalidParameter, TerrapathError

if TYPE_CHECKING:
    from ..scenarios.loader import Scenario

__all__ = ["DROP_SHAPES", "LiveDrive", "LiveOptions"]

#: Shapes the page may drop, with the scenario keyword their size fills.
DROP_SHAPES = {"circle": "radius", "rectangle": "size", "line": "half_length", "point": ""}


@dataclasses.dataclass(frozen=True)
class LiveOptions:
    """Options of a live drive.

    Attributes
    ----------
    speedup : float
        Simulated seconds per wall second.
    dt_s : float
        The simulator's time step; one frame per step (0.04 s: 25 frames per second at 1x).
    max_speedup : float
        The largest speed-up the page may ask for.
    max_wall_s : float
        Wall time after which a live drive stops by itself (a forgotten tab).
    """

    speedup: float = option(1.0, gt=0, le=50.0)
    dt_s: float = option(0.04, gt=0, le=0.2)
    max_speedup: float = option(20.0, gt=0, le=50.0)
    max_wall_s: float = option(1800.0, gt=0)

    def __post_init__(self) -> None:
        validate_options(self)


class _Stop(Exception):
    """Ends the live drive from inside the simulator's step."""


class _Restart(Exception):
    """Restarts the session from the vehicle's pose with a new goal."""

    def __init__(self, goal: tuple[float, float]) -> None:
        super().__init__("goal moved")
        self.goal = goal


class _Shifted:
    """A moving obstacle whose clock runs ``offset_s`` ahead (carried over a restart)."""

    def __init__(self, inner: Any, offset_s: float) -> None:
        self.inner, self.offset_s = inner, offset_s

    def at(self, t: float) -> Any:
        return self.inner.at(t + self.offset_s)


class _LiveSim(_Drive):
    """The simulator with the live drive's two hooks (see the module docstring)."""

    live: LiveDrive
    finishing = False

    def sense(self, s_near: float) -> tuple[list[Any], np.ndarray, np.ndarray]:
        moving, cells, costs = super().sense(s_near)
        extra = self.live.take_detections(self)
        if extra is not None:
            cells = np.concatenate([cells.reshape(-1, 2), extra[0]]).astype(np.int64)
            costs = np.concatenate([costs.reshape(-1), extra[1]])
        return moving, cells, costs

    def record(self, steer: float, cte: float) -> None:
        super().record(steer, cte)
        if not self.finishing:
            self.live.on_step(self, steer, cte)

    def finish(self, outcome: str, why: Any) -> Any:
        self.finishing = True
        return super().finish(outcome, why)


def _obstacle(msg: dict[str, Any]) -> Any:
    from ..scenarios.loader import obstacle_from_mapping

    shape = msg.get("shape", "circle")
    if shape not in DROP_SHAPES:
        raise InvalidParameter(
            f"shape: unknown shape {shape!r}; expected one of {', '.join(DROP_SHAPES)}"
        )
    entry: dict[str, Any] = {"shape": shape, "center": [msg.get("x"), msg.get("y")]}
    if DROP_SHAPES[shape]:
        entry[DROP_SHAPES[shape]] = msg.get("size", 2.0)
    if shape == "line":
        entry["orientation"] = msg.get("orientation", "vertical")
    return obstacle_from_mapping(entry, "drop")


class LiveDrive:
    """One live drive of a scenario, in its own thread (see the module docstring).

    Parameters
    ----------
    scenario : Scenario
        With the start, goal and heading to drive.
    emit : callable
        Takes each message (a JSON-ready dict); called from the drive's thread.
    method, replanner : str, optional
        As :func:`terrapath.drive`'s (default: the scenario's).
    options : LiveOptions, optional
    """

    def __init__(
        self,
        scenario: Scenario,
        emit: Callable[[dict[str, Any]], None],
        *,
        method: str | None = None,
        replanner: str | None = None,
        options: LiveOptions | None = None,
    ) -> None:
        self.scenario = scenario
        self.emit = emit
        self.method = method
        self.replanner = replanner
        self.options = options or LiveOptions()
        self.speedup = self.options.speedup
        self.commands: queue.Queue[dict[str, Any]] = queue.Queue()
        self.paused = False
        self._step_once = False
        self._thread: threading.Thread | None = None
        self._anchor = (0.0, 0.0)  # (wall time, simulated time) the pace counts from
        self._sent = {"paths": 0, "replans": 0, "events": 0, "changes": 0}
        self.t_offset = 0.0  # simulated time before the current session (restarts)
        self.dropped: list[Any] = []  # obstacles the user dropped, in the true world
        self.hidden: list[Any] = list(scenario.hidden_obstacles)
        self._pending: list[tuple[np.ndarray, np.ndarray]] = []
        self._wall0 = 0.0
        self.frames = 0
        self._orig_lethal = np.isinf(np.asarray(scenario.grid.cost))
        self.setup_check()

    def setup_check(self) -> None:
        """Check method and re-planner now (the caller's error, before the thread starts)."""
        from ..drive.session import resolve_setup

        resolve_setup(
            self.scenario, self.replanner, None, self.method, {}, None, {"dt_s": self.options.dt_s}
        )

    # ------------------------------------------------------------------ control
    def start(self) -> None:
        """Start the drive's thread."""
        self._thread = threading.Thread(target=self._run, name="terrapath-live", daemon=True)
        self._thread.start()

    def command(self, msg: dict[str, Any]) -> None:
        """Queue a command of the page (thread-safe): ``pause``, ``resume``, ``step``,
        ``speed`` (``speedup``), ``drop`` (``shape``, ``x``, ``y``, ``size``), ``erase``
        (``x``, ``y``), ``goal`` (``x``, ``y``), ``stop``."""
        self.commands.put(msg)

    def stop(self, timeout_s: float = 5.0) -> None:
        """Stop the drive and wait for its thread."""
        self.commands.put({"type": "stop"})
        if self._thread is not None:
            self._thread.join(timeout_s)

    @property
    def alive(self) -> bool:
        return self._thread is not None and self._thread.is_alive()

    # ------------------------------------------------------------------ the thread
    def _sim(self, scenario: Scenario) -> _LiveSim:
        from ..drive.session import resolve_setup
        from ..drive.simulator import deterministic_setup

        opts = {"dt_s": self.options.dt_s, "threaded": True}
        setup = resolve_setup(scenario, self.replanner, None, self.method, {}, None, opts)
        sim = _LiveSim(deterministic_setup(setup, None, opts))
        sim.live = self
        return sim

    def _run(self) -> None:
        scenario = self.scenario
        self._wall0 = time.perf_counter()
        carry: tuple[Any, float] | None = None
        while True:
            try:
                sim = self._sim(scenario)
                if carry is not None:
                    self._carry_over(sim, *carry)
                self._sent = dict.fromkeys(self._sent, 0)
                self._anchor = (time.perf_counter(), 0.0)
                log = sim.run()
            except _Restart as r:
                scenario, carry = self._restarted(sim, r.goal)
                continue
            except _Stop:
                self.emit({"type": "end", "outcome": "stopped", "reason": "stopped by the user"})
                return
            except TerrapathError as exc:
                self.emit({"type": "error", "message": str(exc)})
                return
            except Exception as exc:  # the thread must report, never die silently
                self.emit({"type": "error", "message": f"{type(exc).__name__}: {exc}"})
                return
            self._flush(sim)
            self.emit(
                {
                    "type": "end",
                    "outcome": log.outcome,
                    "reason": log.reason,
                    "summary": log.summary(),
                    "t": self.t_offset + float(log.drive_time_s),
                }
            )
            return

    def _restarted(self, sim: _LiveSim, goal: tuple[float, float]) -> tuple[Scenario, Any]:
        """The scenario of the session after a goal drag, and what to carry over."""
        w = sim.world
        known = np.where(np.isinf(w.known_cost), np.inf, sim.grid.cost)
        grid = sim.grid.with_cost(known)
        x, y, yaw = sim.pose
        scn = dataclasses.replace(
            self.scenario,
            grid=grid,
            start=(x, y),
            heading=yaw,
            goal=goal,
            hidden_obstacles=(),  # the true world is carried over (_carry_over)
        )
        self.t_offset += sim.t
        self.emit({"type": "event", "t": self.t_offset, "kind": "goal-moved", "goal": list(goal)})
        return scn, (w, sim.v)

    def _carry_over(self, sim: _LiveSim, old: Any, v: float) -> None:
        """The old drive's true world, known map and speed into the new one."""
        sim.v = v
        w = sim.world
        w.base_cost = old.base_cost  # the scenario's own costs, not the known map's
        w.known_cost = old.known_cost.copy()
        w.static_lethal = old.static_lethal.copy()
        w.ever_lethal = old.ever_lethal.copy()
        w.extra = list(old.extra)
        # the moving obstacles go on from where they are (shifted once, from their own clock)
        shifted: list[Any] = [
            _Shifted(m.inner if isinstance(m, _Shifted) else m, self.t_offset) for m in old.moving
        ]
        w.moving = shifted  # World reads only their .at(t)
        w.version += 1

    # ------------------------------------------------------------------ the hooks
    def take_detections(self, sim: _LiveSim) -> tuple[np.ndarray, np.ndarray] | None:
        """The cells dropped and erased obstacles changed, as one detection (or None)."""
        if not self._pending:
            return None
        cells = np.concatenate([c for c, _ in self._pending])
        costs = np.concatenate([k for _, k in self._pending])
        self._pending.clear()
        # keep one entry per cell (the last), and leave out what the sensor already reported
        _, last = np.unique(cells[::-1], axis=0, return_index=True)
        keep = np.sort(len(cells) - 1 - last)
        return cells[keep], costs[keep]

    def on_step(self, sim: _LiveSim, steer: float, cte: float) -> None:
        """After the simulator recorded a step: send the frame, keep the pace, take commands."""
        self._flush(sim)
        s = sim.session
        frame: dict[str, Any] = {
            "type": "frame",
            "t": round(self.t_offset + sim.t, 4),
            "pose": [round(sim.pose[0], 4), round(sim.pose[1], 4), round(sim.pose[2], 5)],
            "v": round(sim.v, 4),
            "steer": round(steer, 5),
            "cte": round(cte, 4),
            "replanning": s.pending is not None,
            "speedup": self.speedup,
            "paused": self.paused,
        }
        if sim.world.moving:
            frame["moving"] = [
                np.round(m.at(sim.t).outline_m(24), 3).tolist() for m in sim.world.moving
            ]
        self.emit(frame)
        self.frames += 1
        if time.perf_counter() - self._wall0 > self.options.max_wall_s:
            raise _Stop()
        self._pace(sim)

    def _pace(self, sim: _LiveSim) -> None:
        """Wait until the next step is due (or, paused, for a command); run the commands."""
        if self._step_once:
            self._step_once = False
            self.paused = True
        while True:
            if self.paused:
                timeout: float | None = 0.25
            else:
                wall0, t0 = self._anchor
                due = wall0 + (sim.t + sim.opts.dt_s - t0) / self.speedup
                now = time.perf_counter()
                if due - now < -0.25:  # far behind (a slow re-plan): re-anchor, no burst
                    self._anchor = (now, sim.t)
                    due = now
                timeout = due - now
                if timeout <= 0:
                    timeout = None
            try:
                msg = (
                    self.commands.get_nowait()
                    if timeout is None
                    else self.commands.get(timeout=timeout)
                )
            except queue.Empty:
                if timeout is None or not self.paused:
                    return
                continue
            self._handle(sim, msg)

    def _handle(self, sim: _LiveSim, msg: dict[str, Any]) -> None:
        kind = msg.get("type")
        try:
            if kind == "stop":
                raise _Stop()
            if kind == "pause":
                self.paused = True
                self._state(sim)
            elif kind == "resume":
                self.paused = False
                self._anchor = (time.perf_counter(), sim.t)
                self._state(sim)
            elif kind == "step":
                self.paused = False
                self._step_once = True
                self._anchor = (time.perf_counter(), sim.t)
            elif kind == "speed":
                x = float(msg.get("speedup", 1.0))
                if not (0.0 < x <= self.options.max_speedup):
                    raise InvalidParameter(
                        f"speedup: must be > 0 and <= {self.options.max_speedup:g}, got "
                        f"{msg.get('speedup')!r}"
                    )
                self.speedup = x
                self._anchor = (time.perf_counter(), sim.t)
                self._state(sim)
            elif kind == "drop":
                self._drop(sim, msg)
            elif kind == "erase":
                self._erase(sim, msg)
            elif kind == "goal":
                goal = (float(msg["x"]), float(msg["y"]))
                ix, iy = sim.grid.world_to_cell(*goal, what="goal")
                if np.isinf(sim.world.known_cost[iy, ix]):
                    raise InvalidParameter(
                        f"goal: ({goal[0]:.3f}, {goal[1]:.3f}) m lies in a known obstacle"
                    )
                raise _Restart(goal)
            else:
                raise InvalidParameter(
                    f"type: unknown command {kind!r}; expected one of pause, resume, step, "
                    "speed, drop, erase, goal, stop"
                )
        except (KeyError, TypeError, ValueError) as exc:
            if isinstance(exc, TerrapathError):
                self.emit({"type": "error", "message": str(exc)})
            else:
                self.emit({"type": "error", "message": f"{kind}: malformed command ({exc})"})

    def _state(self, sim: _LiveSim) -> None:
        """Tell the page the pace now (a paused drive sends no frames)."""
        self.emit(
            {
                "type": "state",
                "t": round(self.t_offset + sim.t, 4),
                "paused": self.paused,
                "speedup": self.speedup,
            }
        )

    def _drop(self, sim: _LiveSim, msg: dict[str, Any]) -> None:
        ob = _obstacle(msg)
        mask = ob.rasterize(sim.grid)
        if not mask.any():
            raise InvalidParameter(
                f"drop: the obstacle at ({msg.get('x')}, {msg.get('y')}) m covers no cell of "
                "the map"
            )
        body = sim.grid.with_cost(np.where(mask, np.inf, 1.0))
        from ..motion.primitives import body_overlaps_lethal

        if body_overlaps_lethal(body, sim.vehicle, sim.pose):
            raise InvalidParameter("drop: the obstacle would cover the vehicle; drop it ahead")
        gix, giy = sim.grid.world_to_cell(*sim.scn.goal)
        if mask[giy, gix]:
            raise InvalidParameter("drop: the obstacle would cover the goal")
        sim.world.add_obstacle(ob)
        self.dropped.append(ob)
        w = sim.world
        new = mask & ~np.isinf(w.known_cost)
        iy, ix = np.nonzero(new)
        w.known_cost[iy, ix] = np.inf
        self._pending.append(
            (np.stack([ix, iy], axis=-1).astype(np.int64), np.full(ix.size, np.inf))
        )
        self.emit(
            {
                "type": "dropped",
                "t": round(self.t_offset + sim.t, 4),
                "shape": msg.get("shape", "circle"),
                "outline": np.round(ob.outline_m(48), 3).tolist(),
                "center": [float(ob.center[0]), float(ob.center[1])],
                "size_m": float(msg.get("size", 0.0))
                if DROP_SHAPES[msg.get("shape", "circle")]
                else 0.0,
                "index": len(self.dropped) - 1,
            }
        )

    def _erase(self, sim: _LiveSim, msg: dict[str, Any]) -> None:
        """Remove the dropped or hidden obstacle under (x, y)."""
        from ..maps.obstacles import rasterize_all

        x, y = float(msg["x"]), float(msg["y"])
        ix0, iy0 = sim.grid.world_to_cell(x, y, what="erase")
        found = [
            (group, kind, ob)
            for group, kind in ((self.dropped, "dropped"), (self.hidden, "hidden"))
            for ob in reversed(group)  # the last dropped first
            if ob.rasterize(sim.grid)[iy0, ix0]
        ]
        if not found:
            raise InvalidParameter(
                f"erase: no dropped or hidden obstacle at ({x:.3f}, {y:.3f}) m (the map's own "
                "obstacles stay)"
            )
        group, kind, ob = found[0]
        group.remove(ob)
        w = sim.world
        base = self._orig_lethal
        w.static_lethal = base | rasterize_all(sim.grid, [*self.hidden, *self.dropped])
        w.extra = [o for o in w.extra if o is not ob]
        w.version += 1
        freed = np.isinf(w.known_cost) & ~w.static_lethal & ~w.moving_lethal & ~base
        iy, ix = np.nonzero(freed)
        w.known_cost[iy, ix] = w.base_cost[iy, ix]
        self._pending.append((np.stack([ix, iy], axis=-1).astype(np.int64), w.base_cost[iy, ix]))
        self.emit(
            {
                "type": "erased",
                "t": round(self.t_offset + sim.t, 4),
                "kind": kind,
                "outline": np.round(ob.outline_m(48), 3).tolist(),
            }
        )

    def _flush(self, sim: _LiveSim) -> None:
        """Send what the session recorded since the last frame."""
        s = sim.session
        rec = s.recorder
        sent = self._sent
        off = self.t_offset
        for t, cells, costs in rec.changes[sent["changes"] :]:
            self.emit(
                {
                    "type": "cells",
                    "t": round(off + t, 4),
                    "ix": cells[:, 0].tolist(),
                    "iy": cells[:, 1].tolist(),
                    "lethal": np.isinf(costs).astype(int).tolist(),
                }
            )
        sent["changes"] = len(rec.changes)
        for r in s.replans[sent["replans"] :]:
            self.emit(
                {
                    "type": "replan",
                    "t": round(off + r.time, 4),
                    "elapsed_ms": round(r.elapsed_s * 1e3, 3),
                    "latency_ms": round(r.latency_s * 1e3, 3),
                    "method": r.method,
                    "replanner": r.replanner,
                    "reason": r.reason,
                    "status": r.status,
                    "fallback": r.fallback,
                    "failure_kind": r.failure_kind,
                    "adopted": r.failure_kind == "",
                    "wall_s": round(time.perf_counter() - self._wall0, 4),
                }
            )
        sent["replans"] = len(s.replans)
        for t, xy in rec.paths[sent["paths"] :]:
            self.emit(
                {
                    "type": "path",
                    "t": round(off + t, 4),
                    "xy": np.round(np.asarray(xy, dtype=float), 3).tolist(),
                    "initial": sent["paths"] == 0 and off == 0.0,
                    "wall_s": round(time.perf_counter() - self._wall0, 4),
                }
            )
            sent["paths"] += 1
        for ev in s.events[sent["events"] :]:
            data = {k: v for k, v in ev.items() if isinstance(v, (int, float, str, bool))}
            data["t"] = round(off + float(ev.get("time", 0.0)), 4)
            self.emit({"type": "event", **data})
        sent["events"] = len(s.events)
