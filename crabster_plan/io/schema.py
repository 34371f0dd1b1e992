"""Typed, path-aware reading of YAML documents.

Every accessor takes a *node* (a mapping or list parsed by ``yaml.safe_load``) together with its key path,
and raises :class:`~crabster_plan.io.errors.InputError` naming the file, the full key path and what was
expected. Unknown keys are rejected with a near-miss suggestion, so a typo such as ``diamter_m`` is caught
instead of silently falling back to a default.
"""

from __future__ import annotations

import difflib
import math
from collections.abc import Iterable, Mapping
from pathlib import Path
from typing import Any

import yaml

from crabster_plan.io.errors import InputError

_MISSING = object()


def load_yaml(path: str | Path) -> Any:
    """Read a YAML file with the safe loader; I/O and syntax errors become :class:`InputError`."""
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise InputError(str(path), None, "file not found") from None
    except OSError as exc:
        raise InputError(str(path), None, f"cannot read file ({exc.strerror})") from None
    try:
        return yaml.safe_load(text)
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f" at line {mark.line + 1}, column {mark.column + 1}" if mark else ""
        problem = getattr(exc, "problem", None) or "syntax error"
        raise InputError(str(path), None, f"invalid YAML{where}: {problem}") from None


class Node:
    """A YAML mapping together with the file it came from and its key path."""

    def __init__(self, data: Any, file: str | None, path: str = "") -> None:
        self.file = file
        self.path = path
        if not isinstance(data, Mapping):
            raise self.error(f"expected a mapping, got {_describe(data)}")
        self.data = dict(data)
        self._used: set[str] = set()
        self._known: set[str] = set()  # keys the parser asked about with has() (optional keys)

    # -- error helpers -------------------------------------------------------------------------------
    def key_path(self, key: str | int | None = None) -> str:
        if key is None:
            return self.path or "(top level)"
        if isinstance(key, int):
            return f"{self.path}[{key}]"
        return f"{self.path}.{key}" if self.path else key

    def error(self, expected: str, key: str | int | None = None) -> InputError:
        return InputError(self.file, self.key_path(key), expected)

    # -- access --------------------------------------------------------------------------------------
    def has(self, key: str) -> bool:
        self._known.add(key)
        return key in self.data

    def raw(self, key: str, default: Any = _MISSING) -> Any:
        self._used.add(key)
        if key not in self.data:
            if default is _MISSING:
                spare = [str(k) for k in self.data if k not in self._used and k not in self._known]
                close = difflib.get_close_matches(key, spare, n=1, cutoff=0.8)
                if close:
                    raise self.error(f"unknown key (did you mean {key!r}?); {key!r} is required", close[0])
                raise self.error("required key is missing", key)
            return default
        return self.data[key]

    def child(self, key: str, default: Any = _MISSING) -> Node | None:
        value = self.raw(key, default)
        if value is None and default is None:
            return None
        return Node(value, self.file, self.key_path(key))

    def children(self, key: str, min_len: int = 1) -> list[Node]:
        value = self.raw(key)
        if not isinstance(value, list) or len(value) < min_len:
            raise self.error(f"expected a list of at least {min_len} mapping(s), got {_describe(value)}", key)
        return [Node(v, self.file, f"{self.key_path(key)}[{i}]") for i, v in enumerate(value)]

    def string(self, key: str, default: Any = _MISSING, choices: Iterable[str] | None = None) -> str:
        value = self.raw(key, default)
        if not isinstance(value, str):
            raise self.error(f"expected a string, got {_describe(value)}", key)
        if choices is not None:
            choices = list(choices)
            if value not in choices:
                hint = _suggest(value, choices)
                raise self.error(f"expected one of {', '.join(choices)}, got {value!r}{hint}", key)
        return value

    def number(self, key: str, default: Any = _MISSING, *, min: float | None = None,
               max: float | None = None, positive: bool = False) -> float:
        value = self.raw(key, default)
        return check_number(value, self.file, self.key_path(key), min=min, max=max, positive=positive)

    def integer(self, key: str, default: Any = _MISSING, *, min: int | None = None) -> int:
        value = self.raw(key, default)
        if isinstance(value, bool) or not isinstance(value, int):
            raise self.error(f"expected an integer, got {_describe(value)}", key)
        if min is not None and value < min:
            raise self.error(f"expected an integer >= {min}, got {value}", key)
        return value

    def boolean(self, key: str, default: Any = _MISSING) -> bool:
        value = self.raw(key, default)
        if not isinstance(value, bool):
            raise self.error(f"expected true or false, got {_describe(value)}", key)
        return value

    def vector(self, key: str, length: int, default: Any = _MISSING, *, min: float | None = None,
               positive: bool = False) -> tuple[float, ...]:
        value = self.raw(key, default)
        path = self.key_path(key)
        if not isinstance(value, list | tuple) or len(value) != length:
            raise InputError(self.file, path, f"expected a list of {length} numbers, got {_describe(value)}")
        return tuple(check_number(v, self.file, f"{path}[{i}]", min=min, positive=positive)
                     for i, v in enumerate(value))

    def finish(self) -> None:
        """Reject keys that were never read: they are typos or unsupported options."""
        unknown = [k for k in self.data if k not in self._used]
        if unknown:
            key = unknown[0]
            known = sorted(self._used | self._known)
            hint = _suggest(str(key), known)
            allowed = ", ".join(known)
            raise self.error(f"unknown key{hint}; allowed keys here: {allowed}", str(key))


def check_number(value: Any, file: str | None, path: str, *, min: float | None = None,
                 max: float | None = None, positive: bool = False) -> float:
    """Validate one finite real number (bools rejected) against optional bounds."""
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise InputError(file, path, f"expected a number, got {_describe(value)}")
    x = float(value)
    if not math.isfinite(x):
        raise InputError(file, path, f"expected a finite number, got {value}")
    if positive and x <= 0:
        raise InputError(file, path, f"expected a number > 0, got {value}")
    if min is not None and x < min:
        raise InputError(file, path, f"expected a number >= {min:g}, got {value}")
    if max is not None and x > max:
        raise InputError(file, path, f"expected a number <= {max:g}, got {value}")
    return x


def _suggest(word: str, options: Iterable[str]) -> str:
    close = difflib.get_close_matches(word, list(options), n=1, cutoff=0.6)
    return f" (did you mean {close[0]!r}?)" if close else ""


def _describe(value: Any) -> str:
    if value is None:
        return "nothing (null)"
    if isinstance(value, bool):
        return f"a boolean ({value})"
    if isinstance(value, str):
        return f"the string {value!r}"
    if isinstance(value, list):
        return f"a list of {len(value)}"
    if isinstance(value, dict):
        return "a mapping"
    return repr(value)
