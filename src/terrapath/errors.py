"""Typed errors.

Every invalid input raises a subclass of :class:`TerrapathError` whose message names the field,
the value and what was expected, e.g. ``resolution: must be > 0, got 0.0``. Not finding a path is
*not* an error: it is ``Status.NO_PATH`` on the :class:`~terrapath.PlanResult`.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any, TypeVar

__all__ = [
    "NO_VALUE",
    "GoalBlocked",
    "InvalidMap",
    "InvalidParameter",
    "OutOfBounds",
    "ScenarioError",
    "StartBlocked",
    "TerrapathError",
    "format_path",
    "format_value",
]


#: A key (mapping or dataclass field) or an index (list) on the way to a field.
PathPart = str | int


class _NoValue:
    """Marker of an error that records no offending value."""

    def __repr__(self) -> str:
        return "NO_VALUE"


NO_VALUE: Any = _NoValue()


def _plain(value: Any, depth: int = 0) -> tuple[Any, bool]:
    """``value`` with NumPy arrays and scalars as plain Python lists and numbers, and whether
    anything was converted (a big array keeps only its first values)."""
    if type(value).__module__ == "numpy" and hasattr(value, "tolist"):
        size = getattr(value, "size", 1)
        if size > 64:  # never list a whole map: the first values tell enough
            return value.reshape(-1)[:16].tolist(), True
        return value.tolist(), True
    if type(value) in (list, tuple) and depth < 4 and len(value) <= 64:
        parts = [_plain(v, depth + 1) for v in value]
        if any(changed for _, changed in parts):
            return type(value)(p for p, _ in parts), True
    return value, False


def format_value(value: Any, limit: int = 120) -> str:
    """One line showing ``value`` in a message: ``repr``, with NumPy values as plain numbers.

    A NumPy array shows as the list of its values (``[1.0, 2.0, 3.0]``, not numpy's ``array(...)``
    repr, which spans a line per row), cut at ``limit`` characters, and a NumPy scalar as the
    number. Other values are their ``repr`` (on one line).

    >>> import numpy as np
    >>> format_value(np.array([[1.0], [2.0]]))
    '[[1.0], [2.0]]'
    >>> format_value((np.float64(50.0), np.float64(1.0))), format_value(-3), format_value("1e-3")
    ('(50.0, 1.0)', '-3', "'1e-3'")
    >>> format_value(np.arange(1e4).reshape(100, 100))
    'an array of shape (100, 100): [0.0, 1.0, 2.0, ..., 15.0, ...'
    """
    plain, changed = _plain(value)
    text = repr(plain)
    if "\n" in text:
        text = " ".join(text.split())
    shape: Any = getattr(value, "shape", None)
    if changed and shape is not None and getattr(value, "size", 1) > 64:
        text = f"an array of shape {tuple(shape)}: {text[:-1]}, ..."
    if changed and len(text) > limit:
        text = text[: limit - 3] + "..."
    return text


def format_path(path: Sequence[PathPart]) -> str:
    """The dotted text of a field path: keys joined by ``.``, indices as ``[i]``.

    >>> format_path(("drive", "sensor", "range_m"))
    'drive.sensor.range_m'
    >>> format_path(("obstacles", 1, "radius"))
    'obstacles[1].radius'
    """
    text = ""
    for part in path:
        if isinstance(part, int):
            text += f"[{part}]"
        else:
            text += f".{part}" if text else str(part)
    return text


class TerrapathError(Exception):
    """Base class of every error terrapath raises for invalid input.

    An error is either message-only, ``InvalidParameter("text")``, or structured: it records
    where the bad input sits (``path``, the keys from the root of the input, e.g.
    ``("drive", "sensor", "range_m")``), the offending ``value`` and what was ``expected``, and
    composes its message from them. Callers that hand the input down re-root the path with
    :meth:`within` (or :meth:`at`) instead of editing the text.

    Parameters
    ----------
    problem : str
        What is wrong, without the path: ``"must be > 0, got -3"``. Composed from ``value`` and
        ``expected`` when empty.
    path : tuple of str or int
        Keys and list indices of the bad field; ``()`` for a message-only error.
    value : object
        The offending value (:data:`NO_VALUE` when the error records none).
    expected : str or None
        What was expected, as it follows ``"must be "``: ``"> 0"``, ``"an integer >= 1"``.
    source : str or None
        The file or named input the path starts in (``"bad.yaml"``).

    Examples
    --------
    >>> err = InvalidParameter(path=("range_m",), value=-3, expected="> 0")
    >>> str(err)
    'range_m: must be > 0, got -3'
    >>> str(err.within("drive", "sensor"))
    'drive.sensor.range_m: must be > 0, got -3'
    >>> str(InvalidParameter("no map").within("scenarios", 0))
    'scenarios[0]: no map'
    """

    def __init__(
        self,
        problem: str = "",
        *,
        path: Sequence[PathPart] = (),
        value: Any = NO_VALUE,
        expected: str | None = None,
        source: str | None = None,
    ) -> None:
        if not problem and expected is not None:
            problem = f"must be {expected}" + (
                "" if value is NO_VALUE else f", got {format_value(value)}"
            )
        self.problem = problem
        self.path: tuple[PathPart, ...] = tuple(path)
        self.value = value
        self.expected = expected
        self.source = source
        super().__init__(self._compose())

    def _compose(self) -> str:
        where = format_path(self.path)
        text = f"{where}: {self.problem}" if where else self.problem
        return f"{self.source}: {text}" if self.source else text

    @property
    def field_path(self) -> str:
        """The dotted path (:func:`format_path`), ``""`` for a message-only error."""
        return format_path(self.path)

    def _fields(self) -> dict[str, Any]:
        return {
            "path": self.path,
            "value": self.value,
            "expected": self.expected,
            "source": self.source,
        }

    def _copy(self, cls: type[E] | None = None, **changes: Any) -> E:
        fields = {**self._fields(), **changes}
        new = (cls or type(self))(self.problem, **fields)
        new.__cause__, new.__traceback__ = self.__cause__, self.__traceback__
        return new  # type: ignore[return-value]

    def within(self: E, *prefix: PathPart) -> E:
        """A copy whose path starts with ``prefix`` (the input was one part of a larger one).

        An error that names its ``source`` already is kept whole, as the problem at ``prefix``.
        """
        if self.source is not None:
            return type(self)(str(self), path=prefix, value=self.value, expected=self.expected)
        return self._copy(path=(*prefix, *self.path))

    def at(self: E, *path: PathPart) -> E:
        """A copy with its path replaced by ``path`` (same problem, value and expectation)."""
        return self._copy(path=path)

    def recast(self, cls: type[E], *, source: str | None = None) -> E:
        """The same error as an instance of ``cls`` (e.g. a :class:`ScenarioError`).

        ``source`` names the file the path starts in; an error that names one already is kept
        whole, as the problem, under the new ``source``.
        """
        if source is not None and self.source is not None:
            return cls(str(self), value=self.value, expected=self.expected, source=source)
        return self._copy(cls, source=source if source is not None else self.source)

    def __reduce__(self) -> tuple[Any, ...]:
        # Keyword-only fields: rebuild from them (errors cross process boundaries in sweeps).
        return (_rebuild, (type(self), self.problem, self._fields()))


E = TypeVar("E", bound=TerrapathError)


def _rebuild(cls: type[E], problem: str, fields: dict[str, Any]) -> E:
    return cls(problem, **fields)


class InvalidMap(TerrapathError, ValueError):
    """A cost map, map file or map geometry is invalid (NaN, negative cost, bad header...)."""


class OutOfBounds(TerrapathError, ValueError):
    """A start, goal or query point lies outside the map."""


class StartBlocked(TerrapathError, ValueError):
    """The start lies in a lethal cell."""


class GoalBlocked(TerrapathError, ValueError):
    """The goal lies in a lethal cell."""


class InvalidParameter(TerrapathError, ValueError):
    """An option or argument is unknown, of the wrong type or out of range."""


class ScenarioError(TerrapathError, ValueError):
    """A scenario file is missing, unparsable or fails validation (message holds the YAML path)."""
