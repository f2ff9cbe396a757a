"""One small field-checking helper for every configuration in the project.

Each check takes the dotted name of the field it checks (``solver.tol``,
``humans[1].speed_mps``), returns the value converted to a plain Python type
and raises ``error(field, message)`` otherwise -- by default a
:class:`FieldError`, whose text starts with the field name.  The callers pass
their own error class (``PlannerConfigError``, the simulator's
``ConfigError``, a scenario file's ``ScenarioError`` factory) so that every
layer keeps its documented exception while the rules are written once.

Accepted: Python and NumPy numbers (never ``bool`` where a number is
expected: YAML's ``yes`` would otherwise be 1), lists and tuples (and 1-D
arrays) for vectors.  Strings that look like numbers are refused with a hint,
because YAML 1.1 reads ``1e-3`` as text.
"""
from __future__ import annotations

import math
import numbers
from typing import Any, Callable, Iterable, Mapping, Sequence

ErrorFactory = Callable[[str, str], Exception]


class FieldError(ValueError):
    """A configuration field has a bad value.

    Attributes
    ----------
    field : str
        Dotted name of the offending field.
    detail : str
        What is wrong with it.
    """

    def __init__(self, field_name: str, message: str):
        super().__init__(f"{field_name}: {message}")
        self.field = field_name
        self.detail = message

    def __reduce__(self):
        # two constructor arguments: default pickling (str(self)) would not rebuild it
        return type(self), (self.field, self.detail)


def _is_bool(value: Any) -> bool:
    return isinstance(value, bool) or type(value).__name__ == "bool_"


def _text_hint(value: Any) -> str:
    if isinstance(value, str):
        try:
            float(value)
        except ValueError:
            return ""
        return " (YAML 1.1 reads '1e-3' as text: write 1.0e-3)"
    return ""


def number(field: str, value: Any, *, minimum: float | None = None,
           maximum: float | None = None, above: float | None = None,
           allow_inf: bool = False, error: ErrorFactory = FieldError) -> float:
    """A real number (not NaN, finite unless ``allow_inf``), as ``float``.

    Parameters
    ----------
    minimum, maximum : float, optional
        Inclusive bounds.
    above : float, optional
        Strict lower bound (``value > above``), e.g. ``above=0`` for "positive".
    """
    if _is_bool(value) or not isinstance(value, numbers.Real):
        raise error(field, f"expected a number, got {value!r}{_text_hint(value)}")
    try:
        v = float(value)
    except OverflowError:
        raise error(field, "is too large") from None
    if math.isnan(v):
        raise error(field, "is NaN")
    if math.isinf(v) and not allow_inf:
        raise error(field, f"must be finite, got {v}")
    if above is not None and not v > above:
        raise error(field, f"must be > {above:g}, got {v:g}")
    if minimum is not None and v < minimum:
        raise error(field, f"must be >= {minimum:g}, got {v:g}")
    if maximum is not None and v > maximum:
        raise error(field, f"must be <= {maximum:g}, got {v:g}")
    return v


def integer(field: str, value: Any, *, minimum: int | None = None,
            maximum: int | None = None, error: ErrorFactory = FieldError) -> int:
    """An integer (not a bool, not a float with an integral value), as ``int``."""
    if _is_bool(value) or not isinstance(value, numbers.Integral):
        raise error(field, f"expected an integer, got {value!r}")
    v = int(value)
    if minimum is not None and v < minimum:
        raise error(field, f"must be >= {minimum}, got {v}")
    if maximum is not None and v > maximum:
        raise error(field, f"must be <= {maximum}, got {v if v < 10 ** 12 else 'a huge number'}")
    return v


def boolean(field: str, value: Any, *, error: ErrorFactory = FieldError) -> bool:
    """``true`` or ``false`` (a bool or NumPy bool), as ``bool``."""
    if not _is_bool(value):
        raise error(field, f"expected true or false, got {value!r}")
    return bool(value)


def text(field: str, value: Any, *, nonempty: bool = False,
         error: ErrorFactory = FieldError) -> str:
    """A string (non-empty if asked)."""
    if not isinstance(value, str):
        raise error(field, f"expected a string, got {value!r}")
    if nonempty and not value:
        raise error(field, "must not be empty")
    return value


def choice(field: str, value: Any, options: Sequence[str], *,
           error: ErrorFactory = FieldError) -> str:
    """One of ``options`` (the message lists them)."""
    if not isinstance(value, str) or value not in options:
        shown = ", ".join(repr(o) if o == "" else o for o in options)
        raise error(field, f"must be one of {shown}, got {value!r}")
    return value


def vector(field: str, value: Any, size: int | None = None, *,
           minimum: float | None = None, allow_inf: bool = False,
           error: ErrorFactory = FieldError) -> list:
    """A list of numbers (each checked as by :func:`number`), as ``list`` of ``float``.

    Elements are named ``field[i]`` in errors; a wrong length names ``field``.
    """
    if isinstance(value, (str, bytes, Mapping)) or not isinstance(value, Iterable):
        raise error(field, f"expected a list of numbers, got {value!r}")
    items = list(value)
    out = [number(f"{field}[{i}]", v, minimum=minimum, allow_inf=allow_inf, error=error)
           for i, v in enumerate(items)]
    if size is not None and len(out) != size:
        raise error(field, f"expected {size} numbers, got {len(out)}")
    return out


def unknown_keys(field: str, mapping: Mapping, allowed: Iterable[str], *,
                 error: ErrorFactory = FieldError) -> None:
    """Refuse keys of ``mapping`` that are not in ``allowed`` (all are named)."""
    allowed = set(allowed)
    extra = sorted(map(str, set(mapping) - allowed))
    if extra:
        raise error(field, f"unknown field(s) {', '.join(extra)} "
                           f"(allowed: {', '.join(sorted(allowed))})")
