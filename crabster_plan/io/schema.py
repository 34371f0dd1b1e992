"""Typed, path-aware reading of YAML documents.

Every accessor takes a *node* (a mapping or list parsed by ``yaml.safe_load``) together with its key path,
and raises :class:`~crabster_plan.io.errors.InputError` naming the file, the full key path and what was
expected. Unknown keys are rejected with a near-miss suggestion, so a typo such as ``diamter_m`` is caught
instead of silently falling back to a default.
"""

from __future__ import annotations

import contextlib
import contextvars
import difflib
import json
import math
import re
import sys
from collections.abc import Iterable, Iterator, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import yaml

from crabster_plan.io.errors import InputError

_MISSING = object()


# Size caps: beyond them a run would need many GB or hours (issue 12: 5000 intervals grew to 7.9 GB, 100000
# raised MemoryError, 10 million TOPP-RA grid points hung); each is stated in the error message.
MAX_INTERVALS = 1000  # collocation intervals of a plan or a stroke
MAX_JOINT_INTERVALS = 8000  # joints x intervals of one NLP (about 0.4 MB each while CasADi builds it)
MAX_JOINTS = 32  # joints of one NLP (64 states, plus the body's surge)
MAX_RADAU_DEGREE = 9
MAX_QUADRATURE_POINTS = 200  # strips or Gauss points per segment
MAX_GRIDPOINTS = 20000  # TOPP-RA grid points
MAX_SAMPLES_PER_INTERVAL = 100  # verification samples
MAX_WEIGHT = 1.0e6  # objective weights are relative: a huge one only ruins the NLP's scaling
MAX_DURATION_S = 3600.0  # a plan's duration (bounds) or a stroke's period


class _Loader(getattr(yaml, "CSafeLoader", yaml.SafeLoader)):
    """The safe loader (libyaml's parser where PyYAML has it: a robot file parses about 15x faster than with the
    pure-Python one, the same documents), with duplicate keys rejected and ``1e-4``, ``1E+3``, ``.5e-2`` read as
    numbers (YAML 1.1 wants a dot and a signed exponent, so plain PyYAML reads ``1e-4`` as a string)."""


_FLOAT = re.compile(r"""^[-+]?(?:[0-9][0-9_]*(?:\.[0-9_]*)?[eE][-+]?[0-9]+
                            |\.[0-9][0-9_]*(?:[eE][-+]?[0-9]+)?)$""", re.X)
_Loader.add_implicit_resolver("tag:yaml.org,2002:float", _FLOAT, list("-+0123456789."))


def _duplicate_keys(node: yaml.Node, path: str, done: set[int] | None = None) -> tuple[str, int, int] | None:
    """The first key given twice in one mapping of a composed document: (key path, first line, second line).
    A node reached again through an alias is checked once (so nested aliases cannot make this exponential)."""
    done = set() if done is None else done
    if id(node) in done:
        return None
    done.add(id(node))
    if isinstance(node, yaml.MappingNode):
        seen: dict[str, int] = {}
        for key_node, value_node in node.value:
            if key_node.tag == "tag:yaml.org,2002:merge" or not isinstance(key_node, yaml.ScalarNode):
                continue  # keys beside a merge (<<) legitimately override the merged ones
            key = key_node.value
            sub = f"{path}.{key}" if path else key
            line = key_node.start_mark.line + 1
            if key in seen:
                return sub, seen[key], line
            seen[key] = line
            found = _duplicate_keys(value_node, sub, done)
            if found:
                return found
    elif isinstance(node, yaml.SequenceNode):
        for i, item in enumerate(node.value):
            found = _duplicate_keys(item, f"{path}[{i}]", done)
            if found:
                return found
    return None


MAX_YAML_DEPTH = 64  # nesting of [ ] and { }: PyYAML takes ~15 s to give up on a deeply nested document
MAX_YAML_BYTES = 4 << 20


def _flow_depth(text: str) -> int:
    """The deepest nesting of flow collections ([ ], { }) outside quotes and comments (a cheap estimate)."""
    depth = deepest = 0
    quote = None
    comment = False
    for ch in text:
        if comment:
            comment = ch != "\n"
        elif quote:
            quote = None if ch == quote else quote
        elif ch in "\"'":
            quote = ch
        elif ch == "#":
            comment = True
        elif ch in "[{":
            depth += 1
            deepest = max(deepest, depth)
        elif ch in "]}":
            depth -= 1
    return deepest


def read_text(path: str | Path, what: str = "file", max_bytes: int = 256 << 20) -> str:
    """The UTF-8 text of a file; a missing file, a directory, an unreadable, a binary or a huge file is an
    :class:`InputError` naming the file."""
    path = Path(path)
    if path.is_dir():
        raise InputError(str(path), None, f"expected a {what}, got a directory")
    try:
        size = path.stat().st_size
        if size > max_bytes:
            raise InputError(str(path), None, f"expected a {what} of at most {max_bytes >> 20} MB, got "
                             f"{size / 2**20:.0f} MB")
        data = path.read_bytes()
    except FileNotFoundError:
        raise InputError(str(path), None, f"{what} not found") from None
    except OSError as exc:
        raise InputError(str(path), None, f"cannot read {what} ({exc.strerror})") from None
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as exc:
        line = data[:exc.start].count(b"\n") + 1
        raise InputError(str(path), None, f"expected a UTF-8 text {what}, got byte 0x{data[exc.start]:02x} "
                         f"at line {line} (a binary file?)") from None
    if "\x00" in text:
        raise InputError(str(path), None, f"expected a text {what}, got NUL bytes (a binary file?)")
    return text


def read_record(path: str | Path, what: str = "the record crabster-plan writes") -> dict:
    """The JSON object a run recorded in its output folder (``solution.json``, ``stroke.json``, ...); a missing,
    unreadable or malformed one is an :class:`InputError` naming the file and ``what`` was expected."""
    text = read_text(path, "JSON record")
    try:
        data = json.loads(text)
    except ValueError as exc:
        raise InputError(str(path), None, f"expected {what} ({exc})") from None
    if not isinstance(data, dict):
        raise InputError(str(path), None, f"expected {what} (a JSON object)")
    return data


def load_yaml(path: str | Path) -> Any:
    """Read a YAML file with the safe loader (duplicate keys rejected, ``1e-4`` a number); I/O and syntax errors
    become :class:`InputError`."""
    path = Path(path)
    text = read_text(path, "YAML file", MAX_YAML_BYTES)
    if _flow_depth(text) > MAX_YAML_DEPTH:
        raise InputError(str(path), None, f"expected a YAML document nested at most {MAX_YAML_DEPTH} levels deep")
    loader = _Loader(text)
    try:
        node = loader.get_single_node()
        if node is None:
            return None
        dup = _duplicate_keys(node, "")
        if dup:
            raise InputError(str(path), dup[0], f"duplicate key at lines {dup[1]} and {dup[2]}; give each key once")
        return loader.construct_document(node)
    except RecursionError:
        raise InputError(str(path), None, "expected a YAML document nested less deeply") from None
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f" at line {mark.line + 1}, column {mark.column + 1}" if mark else ""
        problem = getattr(exc, "problem", None) or "syntax error"
        raise InputError(str(path), None, f"invalid YAML{where}: {problem}") from None
    finally:
        loader.dispose()


# -- recording: the problem-file reference is what the readers themselves ask for ----------------------------

@dataclass(frozen=True)
class Field:
    """One accessor call seen while :func:`recording`: the ``file`` read, the generalised key ``path`` (list
    indices as ``[]``, keys a user names as ``<name>``), the value's ``form`` (``number > 0``, ``one of a, b``,
    ...), its ``default`` as the reader passed it (``required``, ``optional`` or the value), the ``unit`` and the
    ``doc`` (its meaning) given at the call; ``site`` the call (``module.py:line``, relative to the package), so
    a test can check that the examples reach every accessor call of the readers."""

    file: str | None
    path: str
    form: str
    default: str
    unit: str
    doc: str
    site: str = ""


ASKED = "(asked)"  # the form of a has() question: not a row of the reference, only evidence of an optional key
_PACKAGE = Path(__file__).resolve().parents[1]
_RECORD: contextvars.ContextVar[list[Field] | None] = contextvars.ContextVar("crabster_plan_schema_record",
                                                                            default=None)


@contextlib.contextmanager
def recording() -> Iterator[list[Field]]:
    """Record every accessor call of every :class:`Node` read inside the block (the reference generator runs a
    kind's own reader over example files with this on, so its keys, forms, defaults and bounds are the ones the
    reader validates)."""
    fields: list[Field] = []
    token = _RECORD.set(fields)
    try:
        yield fields
    finally:
        _RECORD.reset(token)


# Units from a key's suffix (longest first); ``unit=`` at the call overrides.
_UNITS = (("_kg_m3", "kg/m^3"), ("_kg_m2", "kg m^2"), ("_N_m_A", "N m/A"), ("_N_m", "N m"), ("_m_s2", "m/s^2"),
          ("_m_s", "m/s"), ("_deg_s", "deg/s"), ("_rad_s", "rad/s"), ("_m3", "m^3"), ("_m2", "m^2"),
          ("_deg", "deg"), ("_rad", "rad"), ("_kg", "kg"), ("_rpm", "rpm"), ("_ohm", "ohm"), ("_W", "W"),
          ("_N", "N"), ("_m", "m"), ("_s", "s"))


def unit_of(key: str) -> str:
    """The unit a key's suffix names (``current_m_s`` -> ``m/s``), or ``""``."""
    return next((u for suffix, u in _UNITS if key.endswith(suffix)), "")


def _bounds(min: float | None, max: float | None, positive: bool = False) -> str:
    """``" > 0"``, ``" >= 1"``, ``" in (0, 1]"``, ``" <= 9"`` or ``""``."""
    lo = ("(", 0.0) if positive and (min is None or min <= 0) else ("[", min) if min is not None else None
    if lo is not None and max is not None:
        return f" in {lo[0]}{lo[1]:g}, {max:g}]"
    if lo is not None:
        return " > 0" if lo[0] == "(" else f" >= {lo[1]:g}"
    return f" <= {max:g}" if max is not None else ""


def _shown(value: Any) -> str:
    if isinstance(value, bool):
        return str(value).lower()
    if isinstance(value, float):
        return f"{value:g}"
    if isinstance(value, list | tuple):
        return "[" + ", ".join(_shown(v) for v in value) + "]"
    if isinstance(value, dict) and not value:
        return "{}"
    if isinstance(value, str):
        return repr(value) if value == "" else value
    return str(value)


class Node:
    """A YAML mapping together with the file it came from and its key path (``pattern``: that path as the
    reference shows it, list indices as ``[]`` and keys a user names as ``<name>``)."""

    def __init__(self, data: Any, file: str | None, path: str = "", pattern: str | None = None) -> None:
        self.file = file
        self.path = path
        self.pattern = re.sub(r"\[\d+\]", "[]", path) if pattern is None else pattern
        self.data: dict = {}
        self._used: set[str] = set()
        self._known: set[str] = set()  # keys the parser asked about with has() (optional keys)
        if not isinstance(data, Mapping):
            raise self.error(f"expected a mapping, got {_describe(data)}")
        self.data = dict(data)

    # -- error helpers -------------------------------------------------------------------------------
    def key_path(self, key: str | int | None = None) -> str:
        if key is None:
            return self.path or "(top level)"
        if isinstance(key, int):
            return f"{self.path}[{key}]"
        return f"{self.path}.{key}" if self.path else key

    def error(self, expected: str, key: str | int | None = None) -> InputError:
        """The error about ``key``; but a key of this mapping that is a near miss of a key the parser asked for
        and did not find (``duraton_s`` for ``duration_s``) is the real cause, so that one is named instead."""
        typo = self._typo()
        if typo is not None and typo[0] != key:
            return InputError(self.file, self.key_path(typo[0]), f"unknown key (did you mean {typo[1]!r}?)")
        return InputError(self.file, self.key_path(key), expected)

    def _typo(self) -> tuple[str, str] | None:
        """(unknown key, the absent key it is a near miss of) or None."""
        asked = [k for k in self._used | self._known if k not in self.data]
        for k in self.data:
            if k in self._used or k in self._known:
                continue
            close = difflib.get_close_matches(str(k), asked, n=1, cutoff=0.8)
            if close:
                return str(k), close[0]
        return None

    def _pattern_of(self, key: str) -> str:
        return f"{self.pattern}.{key}" if self.pattern else key

    def _note(self, key: str, form: str, default: Any, doc: str, unit: str | None, default_doc: str | None,
              name: str | None = None) -> None:
        """Record one accessor call while :func:`recording` is on (the accessors call it only then, so reading a
        file builds no reference text). A key without a default that the reader asked about with :meth:`has`
        first is optional (read only when given)."""
        fields = _RECORD.get()
        if fields is None:
            return
        if default_doc is not None:
            shown = default_doc
        elif default is _MISSING:
            shown = "optional" if key in self._known else "required"
        elif default is None or form == "mapping":
            shown = "optional"
        else:
            shown = _shown(default)
        label = name or key
        frame = sys._getframe(2)  # the reader's call of the accessor (_note <- accessor <- reader)
        caller = Path(frame.f_code.co_filename).resolve()
        site = f"{caller.relative_to(_PACKAGE) if caller.is_relative_to(_PACKAGE) else caller}:{frame.f_lineno}"
        fields.append(Field(self.file, self._pattern_of(label), form, shown,
                            unit_of(label) if unit is None else unit, doc, site))

    # -- access --------------------------------------------------------------------------------------
    def has(self, key: str, *, name: str | None = None) -> bool:
        """Whether ``key`` is given (the reader then knows it: a near miss of it is named). While recording, the
        question is recorded too (form :data:`ASKED`), so a test can find optional keys no example gives."""
        self._known.add(key)
        fields = _RECORD.get()
        if fields is not None:
            fields.append(Field(self.file, self._pattern_of(name or key), ASKED, "", "", ""))
        return key in self.data

    def _get(self, key: str, default: Any = _MISSING) -> Any:
        self._used.add(key)
        if key not in self.data:
            if default is _MISSING:
                raise self.error("required key is missing", key)
            return default
        return self.data[key]

    def raw(self, key: str, default: Any = _MISSING, *, doc: str = "", form: str = "any", unit: str | None = None,
            default_doc: str | None = None, name: str | None = None) -> Any:
        """The value as parsed (the caller checks it); ``form`` says what it may be, for the reference."""
        if _RECORD.get() is not None:
            self._note(key, form, default, doc, unit, default_doc, name)
        return self._get(key, default)

    def child(self, key: str, default: Any = _MISSING, *, doc: str = "", name: str | None = None,
              default_doc: str | None = None) -> Node | None:
        """The mapping under ``key``; ``name`` (e.g. ``<leg name>``) stands for a key the user chooses."""
        if _RECORD.get() is not None:
            self._note(key, "mapping", default, doc, "", default_doc, name)
        value = self._get(key, default)
        if value is None and default is None:
            return None
        return Node(value, self.file, self.key_path(key), self._pattern_of(name or key))

    def children(self, key: str, min_len: int = 1, *, doc: str = "") -> list[Node]:
        if _RECORD.get() is not None:
            self._note(key, f"list of >= {min_len} mappings", _MISSING, doc, "", None)
        value = self._get(key)
        if not isinstance(value, list) or len(value) < min_len:
            raise self.error(f"expected a list of at least {min_len} mapping(s), got {_describe(value)}", key)
        return [Node(v, self.file, f"{self.key_path(key)}[{i}]", f"{self._pattern_of(key)}[]")
                for i, v in enumerate(value)]

    def string(self, key: str, default: Any = _MISSING, choices: Iterable[str] | None = None, *, doc: str = "",
               default_doc: str | None = None, name: str | None = None, form: str | None = None) -> str:
        """A string (among ``choices``); ``form`` describes choices that come from the file (``a leg's name``)."""
        choices = None if choices is None else list(choices)
        if _RECORD.get() is not None:
            self._note(key, form or ("string" if choices is None else "one of " + ", ".join(choices)), default, doc,
                       "", default_doc, name)
        value = self._get(key, default)
        if not isinstance(value, str):
            raise self.error(f"expected a string, got {_describe(value)}", key)
        if choices is not None and value not in choices:
            hint = _suggest(value, choices)
            raise self.error(f"expected one of {', '.join(choices)}, got {value!r}{hint}", key)
        return value

    def number(self, key: str, default: Any = _MISSING, *, min: float | None = None,
               max: float | None = None, positive: bool = False, why: str = "", doc: str = "",
               unit: str | None = None, default_doc: str | None = None, name: str | None = None,
               form: str | None = None) -> float:
        """A finite number within the bounds; ``form`` states bounds that follow from other keys."""
        if _RECORD.get() is not None:
            self._note(key, form or "number" + _bounds(min, max, positive), default, doc, unit, default_doc, name)
        value = self._get(key, default)
        return check_number(value, self.file, self.key_path(key), min=min, max=max, positive=positive, why=why)

    def integer(self, key: str, default: Any = _MISSING, *, min: int | None = None, max: int | None = None,
                why: str = "", doc: str = "", default_doc: str | None = None) -> int:
        """An integer in ``[min, max]``; ``why`` (e.g. the memory a larger value needs) is added to the message."""
        if _RECORD.get() is not None:
            self._note(key, "integer" + _bounds(min, max), default, doc, "", default_doc)
        value = self._get(key, default)
        return check_integer(value, self.file, self.key_path(key), min=min, max=max, why=why)

    def boolean(self, key: str, default: Any = _MISSING, *, doc: str = "") -> bool:
        if _RECORD.get() is not None:
            self._note(key, "boolean", default, doc, "", None)
        value = self._get(key, default)
        if not isinstance(value, bool):
            raise self.error(f"expected true or false, got {_describe(value)}", key)
        return value

    def vector(self, key: str, length: int, default: Any = _MISSING, *, min: float | None = None,
               positive: bool = False, doc: str = "", unit: str | None = None, default_doc: str | None = None,
               per: str | None = None) -> tuple[float, ...]:
        """A list of ``length`` numbers; ``per`` (e.g. ``joint``) names what there is one of, for the reference,
        when the length follows from the robot."""
        if _RECORD.get() is not None:
            bounds = _bounds(min, None, positive)
            form = f"list of numbers{bounds}, one per {per}" if per else f"list of {length} numbers{bounds}"
            self._note(key, form, default, doc, unit, default_doc)
        value = self._get(key, default)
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


def check_integer(value: Any, file: str | None, path: str, *, min: int | None = None, max: int | None = None,
                  why: str = "") -> int:
    """Validate one integer (bools rejected) against optional bounds; ``why`` explains a cap."""
    if isinstance(value, bool) or not isinstance(value, int):
        raise InputError(file, path, f"expected an integer, got {_describe(value)}")
    if (min is not None and value < min) or (max is not None and value > max):
        if max is None:
            want = f"an integer >= {min}"
        elif min is None:
            want = f"an integer <= {max}"
        else:
            want = f"an integer from {min} to {max}"
        why = f" ({why})" if why and max is not None and value > max else ""
        raise InputError(file, path, f"expected {want}{why}, got {value}")
    return value


def check_nlp_size(file: str | None, key: str, joints: int, intervals: int, what: str = "") -> None:
    """The size caps of one NLP (:data:`MAX_JOINTS`, ``MAX_JOINT_INTERVALS``), checked
    before anything is allocated; ``key`` names the intervals (a file key or ``--intervals``)."""
    if joints > MAX_JOINTS:
        raise InputError(file, what or None, f"expected at most {MAX_JOINTS} joints in one problem "
                         f"({2 * MAX_JOINTS} states), got {joints}")
    if joints * intervals > MAX_JOINT_INTERVALS:
        raise InputError(file, key, f"expected joints x intervals <= {MAX_JOINT_INTERVALS} (about 0.4 MB each while "
                         f"the NLP is built; {joints} x {intervals} would need about "
                         f"{0.4e-3 * joints * intervals:.3g} GB), got {intervals} intervals")


def check_number(value: Any, file: str | None, path: str, *, min: float | None = None,
                 max: float | None = None, positive: bool = False, why: str = "") -> float:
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
        raise InputError(file, path, f"expected a number <= {max:g}{f' ({why})' if why else ''}, got {value}")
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


