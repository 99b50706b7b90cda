"""Field-level validation of scenario mappings: every failure is a :class:`ScenarioError`
whose ``field`` is a dotted path (``sources[1].spread``) and whose message says what is wrong.
"""

from __future__ import annotations

import difflib
import math
from collections.abc import Mapping
from typing import Any

from msl_sim.errors import ScenarioError

MISSING = object()


def path(parent: str, key: str) -> str:
    """Dotted field path of ``key`` under ``parent`` (``"" -> key``)."""
    return f"{parent}.{key}" if parent else key


class Validator:
    """Field-level checks that raise :class:`ScenarioError` with dotted paths."""

    def __init__(self, origin: str | None) -> None:
        self.origin = origin

    def fail(self, field: str, message: str) -> ScenarioError:
        """The error to raise for ``field`` (a dotted path) with ``message``."""
        return ScenarioError(field, message, self.origin)

    # -- structure
    def check_finite(self, value: Any, field: str) -> None:
        """NaN or infinity anywhere (dict values, list items, keys) is an error."""
        if isinstance(value, float) and not math.isfinite(value):
            raise self.fail(field or "(root)", f"{value!r} is not a finite number")
        if isinstance(value, Mapping):
            for k, v in value.items():
                self.check_finite(v, path(field, str(k)))
        elif isinstance(value, list | tuple):
            for i, v in enumerate(value):
                self.check_finite(v, f"{field}[{i}]")

    def section(self, data: Mapping, key: str, allowed: tuple[str, ...]) -> dict:
        """A sub-mapping (missing or null = empty) whose keys are all in ``allowed``."""
        raw = data.get(key)
        if raw is None:
            return {}
        if not isinstance(raw, Mapping):
            raise self.fail(key, f"must be a mapping, got {type(raw).__name__}")
        self.keys(raw, key, allowed)
        return dict(raw)

    def keys(self, d: Mapping, parent: str, allowed: tuple[str, ...]) -> None:
        """Every key of ``d`` is in ``allowed`` (else: unknown key, with a close match)."""
        for k in d:
            if not isinstance(k, str) or k not in allowed:
                close = difflib.get_close_matches(str(k), allowed, n=1)
                hint = f" (did you mean {close[0]!r}?)" if close else ""
                raise self.fail(
                    path(parent, str(k)),
                    f"unknown key {k!r}{hint}; allowed: {', '.join(allowed)}",
                )

    # -- scalars
    def number(
        self,
        d: Mapping,
        key: str,
        parent: str,
        default: Any = MISSING,
        *,
        positive: bool = False,
        nonneg: bool = False,
        upper: float | None = None,
    ) -> float:
        """``d[key]`` as a finite float (``default`` when missing; required without one)."""
        field = path(parent, key)
        v = d.get(key, MISSING)
        if v is MISSING:
            if default is MISSING:
                raise self.fail(field, "is required")
            return float(default)
        return self.as_number(v, field, positive=positive, nonneg=nonneg, upper=upper)

    def as_number(
        self,
        v: Any,
        field: str,
        *,
        positive: bool = False,
        nonneg: bool = False,
        upper: float | None = None,
    ) -> float:
        """``v`` as a finite float within the given bounds."""
        if isinstance(v, bool) or not isinstance(v, int | float):
            raise self.fail(field, f"must be a number, got {describe(v)}")
        x = float(v)
        if not math.isfinite(x):
            raise self.fail(field, f"{v!r} is not a finite number")
        if positive and x <= 0.0:
            raise self.fail(field, f"must be > 0, got {v!r}")
        if nonneg and x < 0.0:
            raise self.fail(field, f"must be >= 0, got {v!r}")
        if upper is not None and x > upper:
            raise self.fail(field, f"must be <= {upper:g}, got {v!r}")
        return x

    def integer(
        self, d: Mapping, key: str, parent: str, default: Any = MISSING, *, minimum: int = 0
    ) -> int:
        """``d[key]`` as an int >= ``minimum`` (``default`` when missing)."""
        field = path(parent, key)
        v = d.get(key, MISSING)
        if v is MISSING:
            if default is MISSING:
                raise self.fail(field, "is required")
            return int(default)
        if isinstance(v, bool) or not isinstance(v, int):
            raise self.fail(field, f"must be an integer, got {describe(v)}")
        if v < minimum:
            raise self.fail(field, f"must be >= {minimum}, got {v!r}")
        return int(v)

    def boolean(self, d: Mapping, key: str, parent: str, default: bool) -> bool:
        """``d[key]`` as a bool (``default`` when missing)."""
        field = path(parent, key)
        v = d.get(key, default)
        if not isinstance(v, bool):
            raise self.fail(field, f"must be true or false, got {describe(v)}")
        return v

    def string(self, d: Mapping, key: str, parent: str, default: Any = MISSING) -> str:
        """``d[key]`` as a str (``default`` when missing; required without one)."""
        field = path(parent, key)
        v = d.get(key, MISSING)
        if v is MISSING:
            if default is MISSING:
                raise self.fail(field, "is required")
            return str(default)
        if not isinstance(v, str):
            raise self.fail(field, f"must be a string, got {describe(v)}")
        return v

    def choice(self, d: Mapping, key: str, parent: str, default: str, choices: tuple) -> str:
        """``d[key]`` as one of ``choices`` (``default`` when missing)."""
        v = self.string(d, key, parent, default)
        if v not in choices:
            what = {"profile": "profile", "tide": "tide", "model": "beacon model"}.get(key, key)
            raise self.fail(
                path(parent, key), f"unknown {what} {v!r}; expected one of: {', '.join(choices)}"
            )
        return v

    def vector(
        self, v: Any, field: str, length: int | None = None, *, nonneg: bool = False
    ) -> tuple[float, ...]:
        """``v`` as a tuple of finite floats (of ``length`` items when given)."""
        if not isinstance(v, list | tuple):
            raise self.fail(field, f"must be a list of numbers, got {describe(v)}")
        if length is not None and len(v) != length:
            raise self.fail(field, f"must have {length} numbers, got {len(v)}")
        return tuple(self.as_number(x, f"{field}[{i}]", nonneg=nonneg) for i, x in enumerate(v))


def describe(v: Any) -> str:
    """A value for an error message: ``string 'x'``, ``null``, ``int 3``."""
    if isinstance(v, bool):
        return f"boolean {v!r}"
    if isinstance(v, str):
        return f"string {v!r}"
    if v is None:
        return "null"
    return f"{type(v).__name__} {v!r}"
