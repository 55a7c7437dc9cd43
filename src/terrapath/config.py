"""Options declared once per field, and the validation helpers they share.

Each component has exactly one frozen ``*Options`` dataclass whose defaults live in the class
itself (no module-level tunables). Each field declares its kind and range next to its default with
:func:`option`; ``__post_init__`` calls :func:`validate_options`, which checks and coerces every
declared field, so that a bad value fails at construction with a message naming the field, the
value and what was expected. Checks that relate two fields follow as plain code. The same
declarations feed :func:`describe_options` (the docs and ``terrapath options METHOD``).

>>> from dataclasses import dataclass
>>> @dataclass(frozen=True)
... class DemoOptions:
...     weight: float = option(1.0, ge=1.0, doc="heuristic weight")
...     limit: int | None = option(None, kind=int, ge=1)
...     def __post_init__(self) -> None:
...         validate_options(self)
>>> DemoOptions(weight=2).weight
2.0
>>> DemoOptions(limit=0)
Traceback (most recent call last):
...
terrapath.errors.InvalidParameter: limit: must be an integer >= 1, got 0
>>> [(o.name, o.kind, o.range) for o in describe_options(DemoOptions)]
[('weight', 'float', '>= 1.0'), ('limit', 'int', '>= 1, or None')]
"""

from __future__ import annotations

import dataclasses
import inspect
import math
import re
from collections.abc import Callable, Mapping, Sequence
from typing import TYPE_CHECKING, Any, NamedTuple, TypeVar

import numpy as np

from .errors import InvalidParameter, PathPart

__all__ = [
    "EXPONENT_NUMBER",
    "Name",
    "OptionInfo",
    "Spec",
    "as_path",
    "check_finite",
    "check_int_range",
    "check_optional_positive",
    "check_positive",
    "check_range",
    "describe_options",
    "heuristic_weight_option",
    "max_expansions_option",
    "max_time_option",
    "option",
    "option_like",
    "options_from",
    "options_table",
    "spec_of",
    "validate_options",
    "yaml_number",
]

if TYPE_CHECKING:
    from _typeshed import DataclassInstance

#: An options dataclass.
T = TypeVar("T", bound="DataclassInstance")

#: Key of a field's :class:`Spec` in ``dataclasses.field(metadata=...)``.
SPEC_KEY = "terrapath.spec"

#: A field name, a dotted name (``"vehicle.length_m"``) or a path of keys.
Name = str | Sequence[PathPart]

# dots outside brackets separate the keys of a dotted name ("speed_by_cost[5.0]" is one key)
_DOT = re.compile(r"\.(?![^\[]*\])")


def as_path(name: Name) -> tuple[PathPart, ...]:
    """The path of keys a name stands for: ``"vehicle.length_m"`` -> ``("vehicle", "length_m")``."""
    if isinstance(name, str):
        return tuple(_DOT.split(name))
    return tuple(name)


def _fail(name: Name, value: Any, expected: str) -> InvalidParameter:
    return InvalidParameter(path=as_path(name), value=value, expected=expected)


def _is_number(value: Any) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool)


#: A number in exponent notation, the forms YAML 1.1 (PyYAML) reads as strings: ``1e-3``,
#: ``2E5``, ``1.5e3`` (YAML 1.1 wants a dot and a signed exponent). Nothing else in a string
#: is taken for a number: ``"5"``, ``"0.5"``, ``"inf"`` or ``"1e"`` stay strings.
EXPONENT_NUMBER = re.compile(r"[-+]?(?:[0-9]+(?:\.[0-9]*)?|\.[0-9]+)[eE][-+]?[0-9]+")


def yaml_number(value: Any) -> Any:
    """``value`` as a float if it is a string in exponent notation (:data:`EXPONENT_NUMBER`),
    else ``value`` unchanged.

    PyYAML implements YAML 1.1, which reads ``max_time_s: 1e-3`` as the *string* ``"1e-3"``
    (YAML 1.2 and JSON read a number); every place that expects a number accepts such a string.

    >>> yaml_number("1e-3"), yaml_number("2E5"), yaml_number("0.5"), yaml_number(7)
    (0.001, 200000.0, '0.5', 7)
    """
    if isinstance(value, str) and EXPONENT_NUMBER.fullmatch(value.strip()):
        return float(value)
    return value


def check_finite(name: Name, value: Any) -> float:
    """Return ``value`` as float, or raise if it is not a finite number.

    A string in exponent notation (``"1e-3"``, as YAML 1.1 reads ``1e-3``) is that number
    (:func:`yaml_number`); other strings, booleans and non-finite values are refused.
    """
    number = yaml_number(value)
    try:
        ok = _is_number(number) or hasattr(number, "__float__")
        f = float(number) if ok else math.nan
    except (TypeError, ValueError):
        f = math.nan
    if not math.isfinite(f) or isinstance(value, bool):
        raise _fail(name, value, "a finite number")
    return f


def check_positive(name: Name, value: Any) -> float:
    """Return ``value`` as float, or raise if it is not a finite number > 0."""
    f = check_finite(name, value)
    if f <= 0.0:
        raise _fail(name, value, "> 0")
    return f


def check_optional_positive(name: Name, value: Any) -> float | None:
    """``None`` passes; anything else must be a finite number > 0."""
    return None if value is None else check_positive(name, value)


def check_range(name: Name, value: Any, lo: float, hi: float = math.inf) -> float:
    """Return ``value`` as float, or raise if it is outside ``[lo, hi]``."""
    f = check_finite(name, value)
    if not lo <= f <= hi:
        raise _fail(name, value, f">= {lo}" if hi == math.inf else f"in [{lo}, {hi}]")
    return f


def check_int_range(name: Name, value: Any, lo: int, hi: int | None = None) -> int:
    """Return ``value`` as int, or raise if it is not an integer in ``[lo, hi]``."""
    if isinstance(value, bool) or (
        not isinstance(value, (int,)) and not (hasattr(value, "__index__"))
    ):
        raise _fail(name, value, "an integer")
    i = int(value)
    if i < lo or (hi is not None and i > hi):
        bound = f">= {lo}" if hi is None else f"in [{lo}, {hi}]"
        raise _fail(name, value, f"an integer {bound}")
    return i


# ---------------------------------------------------------------------- declared options
_KIND_NAMES: dict[type, str] = {float: "float", int: "int", bool: "bool", str: "str"}
#: Field-name suffix -> unit, for fields that declare none.
_UNIT_SUFFIXES = (
    ("_mps2", "m/s^2"),
    ("_mps", "m/s"),
    ("_per_m", "1/m"),
    ("_per_rad", "cost x m / rad"),
    ("_deg", "deg"),
    ("_cells", "cells"),
    ("_m", "m"),
    ("_s", "s"),
)


@dataclasses.dataclass(frozen=True)
class Spec:
    """What one options field accepts: its kind, bounds or choices, unit and a one-line doc.

    Attributes
    ----------
    kind : type
        ``float`` (any finite real, stored as float), ``int`` (an integer, numpy ones included,
        stored as int), ``bool`` (Python or numpy bool, stored as bool), ``str`` (one of
        ``choices``, or any non-empty string without them) or ``object`` (not checked here: the
        class checks it in code; ``label`` names it in the docs).
    lo, hi : float or None
        Bounds; ``None``: unbounded on that side.
    lo_open, hi_open : bool
        Whether ``lo`` / ``hi`` themselves are excluded.
    choices : tuple of str
        The accepted strings of a ``str`` field.
    fold_case : bool
        Accept ``choices`` in any case and store them lower-cased.
    optional : bool
        ``None`` is accepted (and kept).
    convert : callable or None
        Applied to the value before the check (e.g. ``True`` -> ``"always"``).
    unit, doc, label : str
        Unit of the value, one-line description and, for ``object`` fields, the kind shown.
    hint : str
        Added to what a ``str`` field expects (``"(or a bool)"`` when ``convert`` takes one).
    """

    kind: type = float
    lo: float | None = None
    hi: float | None = None
    lo_open: bool = False
    hi_open: bool = False
    choices: tuple[str, ...] = ()
    fold_case: bool = False
    optional: bool = False
    convert: Callable[[Any], Any] | None = None
    unit: str = ""
    doc: str = ""
    label: str = ""
    hint: str = ""

    @property
    def bounds_text(self) -> str:
        """The bounds as written in messages: ``"> 0"``, ``">= 1.0"``, ``"in (0, 360]"``."""
        lo, hi = self.lo, self.hi
        if lo is not None and hi is not None:
            return f"in {'(' if self.lo_open else '['}{lo}, {hi}{')' if self.hi_open else ']'}"
        if lo is not None:
            return f"{'>' if self.lo_open else '>='} {lo}"
        if hi is not None:
            return f"{'<' if self.hi_open else '<='} {hi}"
        return ""

    @property
    def expected(self) -> str:
        """What a value must be, as it follows ``"must be "`` in a message."""
        if self.kind is int:
            return f"an integer {self.bounds_text}".rstrip()
        if self.kind is bool:
            return "true or false"
        if self.kind is str:
            text = f"one of {', '.join(self.choices)}" if self.choices else "a non-empty string"
            return f"{text} {self.hint}".rstrip()
        return self.bounds_text or ("a finite number" if self.kind is float else "")

    def _in_bounds(self, x: float) -> bool:
        lo, hi = self.lo, self.hi
        if lo is not None and (x <= lo if self.lo_open else x < lo):
            return False
        return not (hi is not None and (x >= hi if self.hi_open else x > hi))

    def check(self, name: Name, value: Any) -> Any:
        """Return ``value`` coerced to the kind, or raise :class:`InvalidParameter`."""
        if value is None and self.optional:
            return None
        if self.convert is not None:
            value = self.convert(value)
        if self.kind is float:
            out: Any = check_finite(name, value)
        elif self.kind is int:
            out = check_int_range(name, value, -(1 << 62))
        elif self.kind is bool:
            if not isinstance(value, (bool, np.bool_)):
                raise _fail(name, value, self.expected)
            return bool(value)
        elif self.kind is str:
            return self._check_str(name, value)
        else:
            return value
        if not self._in_bounds(out):
            raise _fail(name, value, self.expected)
        return out

    def _check_str(self, name: Name, value: Any) -> str:
        ok = isinstance(value, str) and bool(value)
        out = value.lower() if ok and self.fold_case else value
        if not ok or (self.choices and out not in self.choices):
            raise _fail(name, value, self.expected)
        return out

    @property
    def kind_text(self) -> str:
        """The kind as the docs show it (``"int"``, ``"float"``, the ``label``...)."""
        return self.label or _KIND_NAMES.get(self.kind, "any")

    @property
    def range_text(self) -> str:
        """The accepted values as the docs show them: ``"> 0, or None"``."""
        text = self.expected if self.kind in (str, bool) else self.bounds_text
        if self.kind is str and not self.choices:
            text = ""
        if self.optional:
            text = f"{text}, or None" if text else "or None"
        return text


def option(
    default: Any = dataclasses.MISSING,
    *,
    kind: type | None = None,
    ge: float | None = None,
    gt: float | None = None,
    le: float | None = None,
    lt: float | None = None,
    choices: Sequence[str] = (),
    fold_case: bool = False,
    optional: bool = False,
    convert: Callable[[Any], Any] | None = None,
    unit: str = "",
    doc: str = "",
    label: str = "",
    hint: str = "",
) -> Any:
    """A dataclass field with its :class:`Spec`: declare an option's range next to its default.

    ``kind`` defaults to ``str`` when ``choices`` are given, else to the default's type (bool,
    int, str), else ``float``. ``ge``/``gt`` and ``le``/``lt`` are the closed/open lower and
    upper bounds, shown in messages as written (``gt=0`` reads ``> 0``, ``ge=0.0`` ``>= 0.0``).
    A ``None`` default makes the option optional.
    """
    if (ge is not None and gt is not None) or (le is not None and lt is not None):
        raise TypeError("option: give at most one lower (ge/gt) and one upper (le/lt) bound")
    if kind is None:
        if choices:
            kind = str
        elif isinstance(default, (bool, int, str)):
            kind = type(default)
        else:
            kind = float
    spec = Spec(
        kind=kind,
        lo=ge if ge is not None else gt,
        hi=le if le is not None else lt,
        lo_open=gt is not None,
        hi_open=lt is not None,
        choices=tuple(choices),
        fold_case=fold_case,
        optional=optional or default is None,
        convert=convert,
        unit=unit,
        doc=doc,
        label=label,
        hint=hint,
    )
    return dataclasses.field(default=default, metadata={SPEC_KEY: spec})


def option_like(cls: type, name: str) -> Any:
    """A field declared like ``cls``'s field ``name`` (same default and :class:`Spec`)."""
    f = next(f for f in dataclasses.fields(cls) if f.name == name)
    return dataclasses.field(default=f.default, metadata=f.metadata)


def spec_of(field: dataclasses.Field[Any]) -> Spec | None:
    """The :class:`Spec` a field was declared with (``None`` for a plain field)."""
    return field.metadata.get(SPEC_KEY)


def validate_options(obj: Any, root: Name = ()) -> dict[str, Any]:
    """Check and coerce, in place, every declared field of a frozen options instance.

    Call it first thing in ``__post_init__``; checks that relate two fields follow as code.
    Errors name the field under ``root`` (e.g. ``root="vehicle"``: ``vehicle.width_m: ...``).

    Returns
    -------
    dict
        The values as they were given, before coercion, by field name.
    """
    prefix = as_path(root) if root else ()
    given: dict[str, Any] = {}
    for f in dataclasses.fields(obj):
        spec = spec_of(f)
        if spec is None:
            continue
        given[f.name] = value = getattr(obj, f.name)
        object.__setattr__(obj, f.name, spec.check((*prefix, f.name), value))
    return given


class OptionInfo(NamedTuple):
    """One row of :func:`describe_options`."""

    name: str
    kind: str
    range: str
    default: str
    unit: str
    doc: str


def _unit_of(name: str) -> str:
    return next((unit for suffix, unit in _UNIT_SUFFIXES if name.endswith(suffix)), "")


def _docstring_lines(cls: type) -> dict[str, str]:
    """First sentence of each field's entry in the class's numpy-style docstring."""
    lines = inspect.cleandoc(cls.__doc__ or "").splitlines()
    out: dict[str, str] = {}
    for i, line in enumerate(lines):
        head = re.match(r"^([A-Za-z_][\w, ]*) : ", line)
        if not head:
            continue
        body = []
        for text in lines[i + 1 :]:
            if not text.startswith(" ") or not text.strip():
                break
            body.append(text.strip())
        sentence = " ".join(body).replace("``", "").split(". ")[0].rstrip(".")
        for name in head.group(1).split(","):
            out.setdefault(name.strip(), sentence)
    return out


def _default_text(f: dataclasses.Field[Any]) -> str:
    if f.default is not dataclasses.MISSING:
        value = f.default
        return f"{value:.6g}" if isinstance(value, float) else repr(value)
    return "required" if f.default_factory is dataclasses.MISSING else "(computed)"


def describe_options(cls: type) -> list[OptionInfo]:
    """One :class:`OptionInfo` per init field of an options class, from its declarations.

    The one-line ``doc`` is the field's declared doc, else the first sentence of its entry in
    the class docstring; the unit is the declared one, else read from the name's suffix.
    """
    from_doc = _docstring_lines(cls)
    rows = []
    for f in dataclasses.fields(cls):
        if not f.init:
            continue
        spec = spec_of(f) or Spec(kind=object)
        rows.append(
            OptionInfo(
                name=f.name,
                kind=spec.kind_text,
                range=spec.range_text,
                default=_default_text(f),
                unit=spec.unit or _unit_of(f.name),
                doc=spec.doc or from_doc.get(f.name, ""),
            )
        )
    return rows


def options_table(cls: type, markdown: bool = False) -> str:
    """:func:`describe_options` as a text (or Markdown) table: name, kind, range, default, doc."""
    head = ("option", "kind", "range", "default", "unit", "description")
    rows = [head, *(tuple(r) for r in describe_options(cls))]
    if markdown:
        lines = ["| " + " | ".join(r) + " |" for r in rows]
        lines.insert(1, "|" + "---|" * len(head))
        return "\n".join(lines)
    widths = [max(len(r[i]) for r in rows) for i in range(len(head) - 1)]
    return "\n".join(
        "  ".join(c.ljust(w) for c, w in zip(r[:-1], widths, strict=True)) + "  " + r[-1]
        for r in rows
    ).rstrip()


def options_from(
    cls: type[T], options: T | Mapping[str, Any] | None, context: Name, **kwargs: Any
) -> T:
    """Build a frozen options dataclass from an instance, a mapping and/or keyword overrides.

    Unknown keys raise :class:`InvalidParameter` naming the key, the context and the valid keys,
    so that a typo'd keyword never passes silently. ``context`` is a label (``"plan(...)"``) or a
    path of keys (``("drive", "sensor")``) put before the problem; ``()`` leaves the error at the
    root, for the caller to re-root with :meth:`~terrapath.errors.TerrapathError.within`.
    """
    at: tuple[PathPart, ...] = (context,) if isinstance(context, str) and context else ()
    if not isinstance(context, str):
        at = tuple(context)
    if options is None:
        base: dict[str, Any] = {}
    elif isinstance(options, cls):
        base = {f.name: getattr(options, f.name) for f in dataclasses.fields(options)}
    elif isinstance(options, Mapping):
        base = dict(options)
    else:
        raise InvalidParameter(
            f"options must be a {cls.__name__} or a mapping, got {type(options).__name__}",
            path=at,
        )
    base.update(kwargs)
    valid = {f.name for f in dataclasses.fields(cls) if f.init}
    unknown = sorted(set(base) - valid)
    if unknown:
        raise InvalidParameter(
            f"unknown option {unknown[0]!r}; expected one of {', '.join(sorted(valid))}",
            path=at,
            value=unknown[0],
        )
    return cls(**base)


#: The limits every search's frozen options share, declared once (see the ``*_option`` helpers).
SEARCH_LIMITS: Mapping[str, Spec] = {
    "heuristic_weight": Spec(float, lo=1.0, doc="weight w >= 1 on the heuristic; 1 is optimal"),
    "max_expansions": Spec(int, lo=1, optional=True, doc="expansion limit; None: none"),
    "max_time_s": Spec(float, lo=0, lo_open=True, optional=True, doc="wall-time limit; None: none"),
}


def heuristic_weight_option(default: float = 1.0) -> Any:
    """The ``heuristic_weight`` field of a search's options (>= 1)."""
    return dataclasses.field(
        default=default, metadata={SPEC_KEY: SEARCH_LIMITS["heuristic_weight"]}
    )


def max_expansions_option(default: int | None = None) -> Any:
    """The ``max_expansions`` field of a search's options (an integer >= 1, or None)."""
    return dataclasses.field(default=default, metadata={SPEC_KEY: SEARCH_LIMITS["max_expansions"]})


def max_time_option(default: float | None = None) -> Any:
    """The ``max_time_s`` field of a search's options (> 0 seconds, or None).

    Every planning method passes its own default budget (its options docstring says why;
    docs/design-notes.md, "Every search has a default time budget"), as nav2's planner server
    gives every plan one; ``None`` given explicitly means no limit.
    """
    return dataclasses.field(default=default, metadata={SPEC_KEY: SEARCH_LIMITS["max_time_s"]})
