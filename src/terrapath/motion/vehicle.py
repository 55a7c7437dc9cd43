"""The vehicle: body, steering, attitude and acceleration limits of a car-like robot.

The physical limits every component reads live here (docs/conventions.md, Elevation, slope and time): the pitch and roll
a pose may have, and the lateral, forward and braking accelerations. Speeds on terrain come
from :class:`terrapath.motion.speed.SpeedModel`; this class says what the body can take.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..config import option, validate_options
from ..errors import InvalidParameter

__all__ = ["Vehicle", "as_vehicle"]


@dataclass(frozen=True)
class Vehicle:
    """A car-like vehicle (the reference is the report's quad bike).

    The pose ``(x, y, yaw)`` is the centre of the rear axle. The body rectangle spans
    ``[-rear_overhang_m, length_m - rear_overhang_m]`` along the heading and ``+/- width_m / 2``
    across it.

    Parameters
    ----------
    length_m, width_m : float
        Body size, metres (> 0).
    wheelbase_m : float
        Rear-to-front axle distance, metres (> 0, <= length).
    max_steer_deg : float
        Steering lock in degrees, in (0, 90).
    rear_overhang_m : float or None
        Body behind the rear axle; ``None`` means ``(length - wheelbase) / 2``.
    speed_mps : float
        Nominal (top) speed, metres per second (the report: 5 mph = 2.235 m/s).
    max_pitch_deg : float, default 15
        Largest nose-up or nose-down pitch of a pose, degrees, in (0, 60). Quad-bike owners'
        manuals and farm-safety guidance advise against climbing or descending much steeper
        than about 15 degrees (the rider's weight shifts and the front wheels lift on the
        climb); we take that conservative figure.
    max_roll_deg : float, default 20
        Largest side tilt of a pose, degrees, in (0, 60). A quad bike's static stability
        factor (half track over centre-of-mass height, about 0.6-0.8 with a rider) puts its
        static tip-over angle near 30-40 degrees; 20 degrees keeps a margin for bumps and
        turning on the slope (the 20-25 degree range usually quoted for working quads).
        It is larger than the pitch limit, so a hill too steep to climb head-on may still be
        crossed along its contours.
    lateral_accel_mps2 : float, default 1.0
        Lateral acceleration limit ``a_lat`` (> 0): curvature ``kappa`` limits the speed to
        ``sqrt(a_lat / |kappa|)``.
    accel_mps2, decel_mps2 : float, default 0.8 and 1.5
        Forward acceleration and braking limits in normal driving (> 0).

    Examples
    --------
    >>> from terrapath import Vehicle
    >>> round(Vehicle().min_turn_radius, 3)
    2.1
    """

    length_m: float = option(1.24, gt=0)
    width_m: float = option(0.74, gt=0)
    wheelbase_m: float = option(0.87, gt=0)
    max_steer_deg: float = option(22.5, gt=0, lt=90)
    rear_overhang_m: float | None = option(None, ge=0.0)
    speed_mps: float = option(2.235, gt=0)
    max_pitch_deg: float = option(15.0, gt=0, lt=60)
    max_roll_deg: float = option(20.0, gt=0, lt=60)
    lateral_accel_mps2: float = option(1.0, gt=0)
    accel_mps2: float = option(0.8, gt=0)
    decel_mps2: float = option(1.5, gt=0)

    def __post_init__(self) -> None:
        given = validate_options(self, root="vehicle")
        if self.wheelbase_m > self.length_m:
            raise InvalidParameter(
                f"must be <= length_m ({self.length_m}), got {self.wheelbase_m}",
                path=("vehicle", "wheelbase_m"),
                value=self.wheelbase_m,
            )
        if self.rear_overhang_m is None:
            object.__setattr__(self, "rear_overhang_m", (self.length_m - self.wheelbase_m) / 2.0)
        elif self.rear_overhang_m > self.length_m:
            raise InvalidParameter(
                path=("vehicle", "rear_overhang_m"),
                value=given["rear_overhang_m"],
                expected=f"in [0.0, {self.length_m}]",
            )

    @property
    def max_steer_rad(self) -> float:
        return math.radians(self.max_steer_deg)

    @property
    def max_tan_pitch(self) -> float:
        """``tan(max_pitch_deg)``: the pitch limit as a gradient along the heading."""
        return math.tan(math.radians(self.max_pitch_deg))

    @property
    def max_tan_roll(self) -> float:
        """``tan(max_roll_deg)``: the roll limit as a gradient across the heading."""
        return math.tan(math.radians(self.max_roll_deg))

    @property
    def max_tan_slope(self) -> float:
        """Steepest gradient crossable in some heading: ``hypot(tan pitch, tan roll)`` limits.

        A cell steeper than this is impassable in every heading (docs/conventions.md, Elevation, slope and time).
        """
        return math.hypot(self.max_tan_pitch, self.max_tan_roll)

    def attitude_ok(self, tan_pitch: Any, tan_roll: Any) -> Any:
        """Whether a pose with these pitch and roll tangents is within the limits (array-wise).

        >>> Vehicle().attitude_ok([0.2, 0.3], [0.3, 0.0]).tolist()
        [True, False]
        """
        eps = 1e-12  # a pose exactly at a limit is allowed, whatever the rounding of tan()
        return (np.abs(tan_pitch) <= self.max_tan_pitch + eps) & (
            np.abs(tan_roll) <= self.max_tan_roll + eps
        )

    @property
    def min_turn_radius(self) -> float:
        """Minimum turning radius of the rear axle centre, metres: ``wheelbase / tan(max_steer)``."""
        return self.wheelbase_m / math.tan(self.max_steer_rad)

    @property
    def inscribed_radius_m(self) -> float:
        """Radius of the largest circle inside the body: half the width, metres."""
        return self.width_m / 2.0

    @property
    def circumscribed_radius_m(self) -> float:
        """Radius about the rear axle centre of the smallest circle holding the body, metres."""
        assert self.rear_overhang_m is not None
        front = self.length_m - self.rear_overhang_m
        return math.hypot(max(front, self.rear_overhang_m), self.width_m / 2.0)


def as_vehicle(value: Any, what: str = "vehicle") -> Vehicle | None:
    """``value`` as a :class:`Vehicle`: ``None`` stays ``None``, a string names a preset.

    A planner's ``vehicle`` argument goes through this, so that ``vehicle="car"`` plans for
    :func:`~terrapath.motion.presets.vehicle_preset`'s car instead of being ignored, and any
    other type is refused by name.

    >>> round(as_vehicle("car").min_turn_radius, 2), as_vehicle(None)
    (3.86, None)
    >>> as_vehicle(3)
    Traceback (most recent call last):
    ...
    terrapath.errors.InvalidParameter: vehicle: must be a terrapath.Vehicle or a preset name (quad-bike, turtlebot3, turtlebot3-waffle, car), got int 3
    """
    if value is None or isinstance(value, Vehicle):
        return value
    from .presets import VEHICLE_PRESETS, vehicle_preset

    if isinstance(value, str):
        return vehicle_preset(value)
    raise InvalidParameter(
        f"{what}: must be a terrapath.Vehicle or a preset name ({', '.join(VEHICLE_PRESETS)}), "
        f"got {type(value).__name__} {value!r}"
    )
