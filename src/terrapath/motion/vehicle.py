"""The vehicle: body rectangle and steering limits of a car-like (kinematic bicycle) robot."""

from __future__ import annotations

import math
from dataclasses import dataclass

from ..config import option, validate_options
from ..errors import InvalidParameter

__all__ = ["Vehicle"]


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
        Nominal speed, metres per second (the report: 5 mph = 2.235 m/s).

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
