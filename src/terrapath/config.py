"""Validation helpers shared by every frozen options dataclass.

Each component has exactly one frozen ``*Options`` dataclass whose defaults live in the class
itself (no module-level tunables). ``__post_init__`` validates with the helpers below so that a bad
value fails at construction with a message naming the field, the value and what was expected.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping
from typing import Any, TypeVar

from .errors import InvalidParameter

__all__ = [
    "check_finite",
    "check_int_range",
    "check_optional_positive",
    "check_positive",
    "check_range",
    "check_search_limits",
    "options_from",
]

T = TypeVar("T")


def _is_number(value: Any) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool)


def check_finite(name: str, value: Any) -> float:
    """Return ``value`` as float, or raise if it is not a finite number."""
    try:
        ok = _is_number(value) or hasattr(value, "__float__")
        f = float(value) if ok else math.nan
    except (TypeError, ValueError):
        f = math.nan
    if not math.isfinite(f) or isinstance(value, bool):
        raise InvalidParameter(f"{name}: must be a finite number, got {value!r}")
    return f


def check_positive(name: str, value: Any) -> float:
    """Return ``value`` as float, or raise if it is not a finite number > 0."""
    f = check_finite(name, value)
    if f <= 0.0:
        raise InvalidParameter(f"{name}: must be > 0, got {value!r}")
    return f


def check_optional_positive(name: str, value: Any) -> float | None:
    """``None`` passes; anything else must be a finite number > 0."""
    return None if value is None else check_positive(name, value)


def check_range(name: str, value: Any, lo: float, hi: float = math.inf) -> float:
    """Return ``value`` as float, or raise if it is outside ``[lo, hi]``."""
    f = check_finite(name, value)
    if not lo <= f <= hi:
        bound = f">= {lo}" if hi == math.inf else f"in [{lo}, {hi}]"
        raise InvalidParameter(f"{name}: must be {bound}, got {value!r}")
    return f


def check_int_range(name: str, value: Any, lo: int, hi: int | None = None) -> int:
    """Return ``value`` as int, or raise if it is not an integer in ``[lo, hi]``."""
    if isinstance(value, bool) or (
        not isinstance(value, (int,)) and not (hasattr(value, "__index__"))
    ):
        raise InvalidParameter(f"{name}: must be an integer, got {value!r}")
    i = int(value)
    if i < lo or (hi is not None and i > hi):
        bound = f">= {lo}" if hi is None else f"in [{lo}, {hi}]"
        raise InvalidParameter(f"{name}: must be an integer {bound}, got {value!r}")
    return i


def options_from(
    cls: type[T], options: T | Mapping[str, Any] | None, context: str, **kwargs: Any
) -> T:
    """Build a frozen options dataclass from an instance, a mapping and/or keyword overrides.

    Unknown keys raise :class:`InvalidParameter` naming the key, the context and the valid keys,
    so that a typo'd keyword never passes silently.
    """
    if options is None:
        base: dict[str, Any] = {}
    elif isinstance(options, cls):
        base = {f.name: getattr(options, f.name) for f in dataclasses.fields(options)}
    elif isinstance(options, Mapping):
        base = dict(options)
    else:
        raise InvalidParameter(
            f"{context}: options must be a {cls.__name__} or a mapping, got {type(options).__name__}"
        )
    base.update(kwargs)
    valid = {f.name for f in dataclasses.fields(cls) if f.init}
    unknown = sorted(set(base) - valid)
    if unknown:
        raise InvalidParameter(
            f"{context}: unknown option {unknown[0]!r}; expected one of {', '.join(sorted(valid))}"
        )
    return cls(**base)


def check_search_limits(options: Any) -> None:
    """Validate, in place, the fields every search's frozen options share.

    ``heuristic_weight`` (>= 1; skipped when the class has none), ``max_expansions`` (an integer
    >= 1 or None) and ``max_time_s`` (> 0 or None). Call it from ``__post_init__``.
    """
    if hasattr(options, "heuristic_weight"):
        object.__setattr__(
            options,
            "heuristic_weight",
            check_range("heuristic_weight", options.heuristic_weight, 1.0),
        )
    if options.max_expansions is not None:
        object.__setattr__(
            options, "max_expansions", check_int_range("max_expansions", options.max_expansions, 1)
        )
    object.__setattr__(
        options, "max_time_s", check_optional_positive("max_time_s", options.max_time_s)
    )
