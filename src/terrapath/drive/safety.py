"""The safety monitor of a :class:`~.session.DriveSession`: the collision monitor on the known
map, the failsafe brake before a blocked path, the emergency stop and the back-up recoveries."""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from typing import TYPE_CHECKING, Any

import numpy as np

from ..motion.kinematics import bicycle_step
from ..motion.primitives import body_overlaps_lethal
from .failure import FailureKind, ReplanFailure
from .options import DriveOptions
from .recovery import RecoveryBudget, goal_connected
from .tracker import Tracker, TrackPath

if TYPE_CHECKING:
    from ..maps.grid import GridMap
    from ..motion.vehicle import Vehicle
    from .replan import PlanningMap

__all__ = ["SafetyMonitor"]


class SafetyMonitor:
    """What keeps the vehicle off known obstacles, and how it backs out of a dead end.

    Holds the failsafe and emergency-stop flags, the back-up in progress
    (:attr:`recovery_left`, metres), the recovery budget (:class:`~.recovery.RecoveryBudget`),
    a failed re-plan waiting for its back-up (:attr:`recover_for`) and the stuck failure.

    Parameters
    ----------
    opts : DriveOptions
    grid : GridMap
        The map (its geometry).
    vehicle : Vehicle
    tracker : Tracker
        The path tracker, rolled forward by the collision monitor.
    footprints : object
        Footprint tables with ``collides(grid, pose)`` (the collision monitor's checks).
    event : callable
        ``event(kind, **data)``: logs an event of the session.
    slow_mps : float, default 0.3
        Below this speed (m/s) the vehicle counts as stopped for a back-up: the speed
        limiter's floor, which scales with the vehicle (0.3 m/s for the quad bike).
    """

    def __init__(
        self,
        opts: DriveOptions,
        grid: GridMap,
        vehicle: Vehicle,
        tracker: Tracker,
        footprints: Any,
        event: Callable[..., None],
        slow_mps: float = 0.3,
    ) -> None:
        self.opts = opts
        self.slow_mps = float(slow_mps)
        self.grid = grid
        self.res = grid.resolution
        self.vehicle = vehicle
        self.tracker = tracker
        self.footprints = footprints
        self.event = event
        self.body_r = vehicle.circumscribed_radius_m
        self.braking = False
        self.stopping = False
        self.recovery_left = 0.0
        #: steering (rad) of the back-up under way: the tracker's mirrored, 0 for straight
        self.backup_steer = 0.0
        # Recovery manoeuvres at one place (a new series once the vehicle drove on).
        self.recovery = RecoveryBudget(
            opts.max_recoveries, 2.0 * opts.recovery_backup_m + vehicle.length_m
        )
        self.recover_for: str | None = None  # a failed re-plan waiting for its back-up
        self.stuck: ReplanFailure | None = None
        self._known_grid: GridMap | None = None

    # ------------------------------------------------------------------ the known map
    def forget_known(self) -> None:
        """The known map changed: rebuild its grid at the next check."""
        self._known_grid = None

    def _known(self, known: np.ndarray) -> GridMap:
        if self._known_grid is None:
            self._known_grid = self.grid.with_cost(known)
        return self._known_grid

    def reverse_blocked(self, pose: tuple[float, float, float], known: np.ndarray) -> bool:
        """Whether the body at ``pose`` (backing up) overlaps a lethal cell of ``known``."""
        return body_overlaps_lethal(self._known(known), self.vehicle, pose)

    # ------------------------------------------------------------------ the monitors
    def emergency(
        self,
        pose: tuple[float, float, float],
        v: float,
        track: TrackPath,
        hint: float | None,
        known: np.ndarray,
    ) -> bool:
        """Collision monitor: would tracking the path for the stopping distance hit a known obstacle?

        Rolls the tracker forward on the bicycle model (at the current speed ``v``) for the
        stopping distance at the failsafe deceleration plus ``failsafe_margin_m``, checking the
        body exactly against the known map. A point-robot path that the car cannot follow (a
        turn tighter than its lock, a late view of a large obstacle) is caught here before the
        body touches anything.
        """
        o = self.opts
        reach = v * v / (2.0 * o.failsafe_decel_mps2) + o.failsafe_margin_m + v * o.dt_s
        g = self.grid
        x, y, _ = pose
        gx, gy = g.world_to_grid((x, y))
        r = g.metres_to_cells(reach + self.body_r) + 1.0
        x0, x1 = max(0, math.floor(gx - r)), min(g.nx, math.floor(gx + r) + 1)
        y0, y1 = max(0, math.floor(gy - r)), min(g.ny, math.floor(gy + r) + 1)
        at_edge = x0 == 0 or y0 == 0 or x1 == g.nx or y1 == g.ny  # off-map counts as an obstacle
        if not at_edge and not np.isinf(known[y0:y1, x0:x1]).any():
            return False
        known_grid = self._known(known)
        done = 0.0
        step = 0.25 * self.res
        # The steering now holds for the step ahead (the vehicle is commanded once per dt_s):
        # the roll-out steers anew only past it, so a long step is predicted as it will drive.
        committed = v * o.dt_s
        # Roll forward at >= 0.5 m/s, or the speed at which the regulated look-ahead reaches its
        # floor if that is slower (a small robot's: a faster roll-out than it drives would
        # stretch the look-ahead and cut the corners that the vehicle itself keeps to).
        v = max(v, min(0.5, self.tracker.floor_speed_mps))
        steer = 0.0
        k = 0
        while done < reach:
            if k == 0 or (k % 2 == 0 and done >= committed):
                # steer anew every half cell (once the step is driven), check every quarter cell
                cmd = self.tracker.command(pose, v, track, hint)
                hint, steer = cmd.s_near, cmd.steer_rad
            pose = bicycle_step(pose, steer, step, self.vehicle.wheelbase_m)
            done += step
            k += 1
            if self.footprints.collides(known_grid, pose):
                return True
        return False

    def failsafe(
        self, ahead_m: float, v: float, target: float, decel: float
    ) -> tuple[float, float]:
        """Failsafe (report 8.3): the target speed and deceleration that stop the body before
        the blocked part of the path, ``ahead_m`` metres ahead of its front, unless a path is
        ready (event ``failsafe-brake`` when it starts braking)."""
        d_b = ahead_m - self.opts.failsafe_margin_m
        a = self.opts.failsafe_decel_mps2
        stop = v * v / (2.0 * a) + v * self.opts.dt_s
        if d_b <= stop:
            if not self.braking:
                self.braking = True
                self.event("failsafe-brake", distance_m=max(d_b, 0.0), speed_mps=v)
            return 0.0, a
        return min(target, math.sqrt(2.0 * a * d_b)), decel

    def resume(self) -> None:
        """A new path was adopted: end a failsafe brake (event ``failsafe-resume``)."""
        if self.braking:
            self.braking = False
            self.event("failsafe-resume")

    def emergency_stop(self, v: float) -> bool:
        """Hold the emergency stop; True when it starts now (event ``emergency-stop``)."""
        if self.stopping:
            return False
        self.stopping = True
        self.event("emergency-stop", speed_mps=v)
        return True

    # ------------------------------------------------------------------ recoveries
    def back_up(self) -> None:
        """Start a back-up of ``recovery_backup_m``, counted as a recovery."""
        self.recovery.take()
        self.recovery_left = self.opts.recovery_backup_m

    def back_up_or_give_up(self, pose: tuple[float, float, float]) -> bool:
        """Stopped in front of a known obstacle: back up (steered as the session says), then re-plan (a recovery
        behaviour, like nav2's BackUp; event ``recovery``) -- True --, or, after
        ``max_recoveries``, set :attr:`stuck` -- False."""
        if not self.recovery.available():
            self.stuck = ReplanFailure(
                FailureKind.STUCK,
                f"stuck at ({pose[0]:.1f}, {pose[1]:.1f}) m: no drivable way on "
                f"after {self.recovery.used} recoveries",
                pose[:2],
            )
            return False
        self.back_up()
        self.event("recovery", x=pose[0], y=pose[1])
        return True

    def evade(self, pose: Sequence[float]) -> None:
        """Back out of a moving obstacle's way (not counted as a recovery)."""
        self.recovery_left = self.opts.recovery_backup_m
        self.event("moving-obstacle-evade", x=pose[0], y=pose[1])

    def recover_from_pose(
        self,
        reason: str,
        car_like: bool,
        pose: tuple[float, float, float],
        goal: tuple[float, float],
        planning: PlanningMap,
    ) -> bool:
        """After a car-like method found no path from the pose: back up, then re-plan.

        The method's search runs from the vehicle's heading; facing a wall or in a pocket
        narrower than its turns it has no forward way although the goal is still connected to
        the vehicle on the planning map (:func:`~.recovery.goal_connected`). Then the vehicle
        brakes to a stop, backs up straight ``recovery_backup_m`` and re-plans with the same
        method (events ``replan-failed-recovery`` and ``recovery``), at most ``max_recoveries``
        times in a row (:class:`~.recovery.RecoveryBudget`). Returns whether it does so.
        """
        if not car_like:
            return False
        if self.recover_for is not None:
            return True  # a back-up is already due (this re-plan ran while stopping)
        grid = planning.grid_from(planning.snapshot(), pose[:2])
        if not goal_connected(grid, pose[:2], goal):
            return False
        if not self.recovery.available():
            self.event("recovery-exhausted", reason=reason, recoveries=self.recovery.used)
            return False
        self.recover_for = reason
        self.event("replan-failed-recovery", reason=reason, x=pose[0], y=pose[1])
        return True

    def back_up_for_replan(self, v: float, idle: bool, pose: Sequence[float]) -> bool:
        """Once stopped (``v`` below :attr:`slow_mps`, no re-plan in flight: ``idle``), start the
        back-up :meth:`recover_from_pose` asked for."""
        if self.recover_for is None or v >= self.slow_mps or not idle:
            return False
        self.recover_for = None
        self.back_up()
        self.event("recovery", x=pose[0], y=pose[1], after="replan-failed")
        return True
