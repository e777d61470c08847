"""Settings: frozen dataclasses that validate themselves, read from TOML tables and written back.

Every knob of a world, a task, a scene sampler or a training run is a field of
the dataclass that owns it, and its bounds sit beside it (:func:`knob`); the
owner's ``__post_init__`` calls :func:`check`. :func:`from_table` builds an
owner from a TOML table (a nested table for a nested owner) and names the key
at fault; :func:`to_table` writes it back whole, :func:`changed` only what
differs from the defaults (what an evaluation's header records), and
:func:`toml_text` renders tables as a TOML file.
"""

from __future__ import annotations

import dataclasses
import json
import math
import numbers
import tomllib
import types
import typing
from functools import cache
from pathlib import Path
from typing import Any

LARGEST_NUMBER = 1e15  # no scene or training number is anywhere near; a 400-digit integer is a mistake
MAX_DEPTH = 32  # no setting or scene nests half as deep


def knob(default: Any, *, low: float | None = None, high: float | None = None, above: float | None = None,
         ordered: bool = False) -> Any:
    """A dataclass field whose value (each element of a tuple) lies in ``[low, high]`` and above
    ``above``; ``ordered``: a ``(low, high)`` pair with low <= high."""
    return dataclasses.field(default=default, metadata={"low": low, "high": high, "above": above,
                                                        "ordered": ordered})


def check(instance: Any) -> None:
    """Refuse a setting of the wrong kind (its declared type), or a number that is not finite or not
    within its knob's bounds, naming it."""
    owner = type(instance).__name__
    hints = _hints(type(instance))
    for f in dataclasses.fields(instance):
        value = getattr(instance, f.name)
        if not _conforms(hints[f.name], value):
            raise ValueError(f"{owner}.{f.name} must be {_describe(hints[f.name])}, got {value!r}")
        numbers_ = [v for v in (value if isinstance(value, tuple) else (value,))
                    if isinstance(v, numbers.Real) and not isinstance(v, bool)]
        for number in numbers_:
            if not math.isfinite(number):
                raise ValueError(f"{owner}.{f.name} must be finite, got {value!r}")
        meta = f.metadata
        low, high, above = meta.get("low"), meta.get("high"), meta.get("above")
        for number in numbers_:
            if (low is not None and number < low) or (high is not None and number > high):
                raise ValueError(f"{owner}.{f.name} must be {_bounds(low, high)}, got {value!r}")
            if above is not None and number <= above:
                raise ValueError(f"{owner}.{f.name} must be above {above:g}, got {value!r}")
        if meta.get("ordered") and not value[0] <= value[1]:
            raise ValueError(f"{owner}.{f.name} must be (low, high) with low <= high, got {value!r}")


def _bounds(low: float | None, high: float | None) -> str:
    if high is None:
        return f"at least {low:g}"
    if low is None:
        return f"at most {high:g}"
    return f"within [{low:g}, {high:g}]"


@cache
def _hints(cls: type) -> dict[str, Any]:
    return typing.get_type_hints(cls)


def _conforms(kind: Any, value: Any) -> bool:
    """``value`` is of the declared ``kind`` (no conversion: a bool is not a number, a list no tuple)."""
    if dataclasses.is_dataclass(kind):
        return isinstance(value, kind)
    origin, args = typing.get_origin(kind), typing.get_args(kind)
    if origin in (types.UnionType, typing.Union):
        return any(_conforms(a, value) for a in args)
    if origin is tuple:
        if not isinstance(value, tuple):
            return False
        if len(args) == 2 and args[1] is Ellipsis:
            return all(_conforms(args[0], v) for v in value)
        return len(value) == len(args) and all(_conforms(a, v) for a, v in zip(args, value, strict=True))
    if kind is type(None):
        return value is None
    if kind is bool:
        return isinstance(value, bool)
    if kind is int:
        return isinstance(value, numbers.Integral) and not isinstance(value, bool)
    if kind is float:
        return isinstance(value, numbers.Real) and not isinstance(value, bool)
    if kind is str:
        return isinstance(value, str)
    return True


def _describe(kind: Any) -> str:
    origin, args = typing.get_origin(kind), typing.get_args(kind)
    if origin in (types.UnionType, typing.Union):
        return " or ".join(_describe(a) for a in args)
    if origin is tuple:
        if len(args) == 2 and args[1] is Ellipsis:
            return f"a list of {_plural(args[0])}"
        if len(set(args)) == 1:
            return f"a list of {len(args)} {_plural(args[0])}"
        return f"a list of {len(args)}"
    if dataclasses.is_dataclass(kind):
        return f"a {kind.__name__}"
    return _KIND_NAMES.get(kind, repr(kind))


def _plural(kind: Any) -> str:
    return {int: "integers", float: "numbers", str: "strings", bool: "booleans"}.get(kind, "values")


def settable(cls: type) -> list[str]:
    """The keys a table of ``cls`` may hold."""
    return [f.name for f in dataclasses.fields(cls) if f.init]


def from_table(cls: type, table: Any, where: str) -> Any:
    """``cls`` built from a TOML table (nested tables for nested dataclasses); an unknown key, a
    value of the wrong kind or one out of bounds is a ``ValueError`` naming ``where.key``."""
    if not isinstance(table, dict):
        raise ValueError(f"{where} must be a table of keys, got {table!r}")
    known = settable(cls)
    for key in table:
        if key not in known:
            raise ValueError(f"{where}: unknown key {key!r} (known: {', '.join(known)})")
    hints = _hints(cls)
    values = {key: _convert(hints[key], value, f"{where}.{key}") for key, value in table.items()}
    try:
        return cls(**values)
    except ValueError as exc:
        raise ValueError(f"{where}: {exc}") from None


def _convert(kind: Any, value: Any, where: str) -> Any:
    """``value`` read as a ``kind`` (a dataclass, bool, int, float, str, a tuple or ``X | None``)."""
    if dataclasses.is_dataclass(kind):
        return from_table(kind, value, where)
    origin, args = typing.get_origin(kind), typing.get_args(kind)
    if origin in (types.UnionType, typing.Union):
        options = [a for a in args if a is not type(None)]
        if len(options) == 1:
            return _convert(options[0], value, where)
    if origin is tuple:
        if not isinstance(value, (list, tuple)):
            raise ValueError(f"{where} must be a list, got {value!r}")
        if len(args) == 2 and args[1] is Ellipsis:
            return tuple(_convert(args[0], v, f"{where}[{i}]") for i, v in enumerate(value))
        if len(value) != len(args):
            raise ValueError(f"{where} must be a list of {len(args)}, got {value!r}")
        return tuple(_convert(a, v, f"{where}[{i}]") for i, (a, v) in enumerate(zip(args, value, strict=True)))
    if kind is float and isinstance(value, int) and not isinstance(value, bool):
        return float(value)
    if kind in (bool, int, float, str):
        if not _conforms(kind, value):
            raise ValueError(f"{where} must be {_KIND_NAMES[kind]}, got {value!r}")
        return value
    raise TypeError(f"{where}: settings of type {kind!r} cannot be read from a table")


_KIND_NAMES = {bool: "true or false", int: "an integer", float: "a number", str: "a string"}


def to_table(instance: Any) -> dict[str, Any]:
    """Every setting of ``instance`` as plain data (tuples as lists, nested owners as tables)."""
    return {f.name: _plain(getattr(instance, f.name)) for f in dataclasses.fields(instance) if f.init}


def changed(instance: Any, defaults: Any = None) -> dict[str, Any]:
    """The settings of ``instance`` that differ from its class's defaults, nested owners as tables
    of their own changes against the owner's defaults (empty ones left out)."""
    defaults = type(instance)() if defaults is None else defaults
    out: dict[str, Any] = {}
    for f in dataclasses.fields(instance):
        value, default = getattr(instance, f.name), getattr(defaults, f.name)
        if dataclasses.is_dataclass(value) and type(value) is type(default):
            inner = changed(value, default)
            if inner:
                out[f.name] = inner
        elif value != default:
            out[f.name] = _plain(value)
    return out


def _plain(value: Any) -> Any:
    if dataclasses.is_dataclass(value):
        return to_table(value)
    if isinstance(value, tuple):
        return [_plain(v) for v in value]
    return value


def check_magnitudes(value: Any, where: str) -> None:
    """Refuse numbers no float can hold (a 400-digit TOML integer) and tables or lists nested deeper
    than ``MAX_DEPTH``, naming the key, before any arithmetic overflows or any recursion runs out
    somewhere without a name. (It walks the data with a stack of its own: no recursion here.)"""
    stack = [(value, where, 0)]
    while stack:
        item, at, depth = stack.pop()
        if isinstance(item, (dict, list, tuple)):
            if depth >= MAX_DEPTH:
                raise ValueError(f"{at or 'the data'} nests deeper than {MAX_DEPTH} levels")
            children = item.items() if isinstance(item, dict) else enumerate(item)
            for key, child in children:
                name = f"{at}[{key}]" if not isinstance(item, dict) else f"{at}.{key}" if at else str(key)
                stack.append((child, name, depth + 1))
        elif isinstance(item, int) and not isinstance(item, bool) and abs(item) > LARGEST_NUMBER:
            raise ValueError(f"{at} must be a number of ordinary size, got a {len(str(abs(item)))}-digit integer")


def read_toml(file: Path, error: type[ValueError] = ValueError, magnitudes: bool = True) -> tuple[str, dict[str, Any]]:
    """A TOML file's text and data, every way it can be unreadable an ``error`` naming the file: not
    UTF-8, not TOML, nested deeper than Python's parser reaches, and (``magnitudes``; a reader that
    checks each table itself, to name the line, does without) nested deeper than ``MAX_DEPTH`` or
    with numbers no float holds."""
    try:
        text = file.read_text(encoding="utf-8")
    except UnicodeDecodeError as exc:
        raise error(f"{file}: not UTF-8 text (byte {exc.start}: {exc.reason})") from None
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise error(f"{file}: {exc}") from None
    except RecursionError:
        raise error(f"{file}: nests deeper than {MAX_DEPTH} levels") from None
    try:
        if magnitudes:
            check_magnitudes(data, "")
    except ValueError as exc:
        raise error(f"{file}: {exc}") from None
    return text, data


def toml_text(tables: dict[str, Any]) -> str:
    """``tables`` (plain data: keys to scalars, lists and nested tables) as TOML that ``tomllib``
    reads back to the same data; keys first, then each table, its sub-tables after it."""
    lines: list[str] = []
    _write_table(lines, [], tables)
    return "\n".join(lines).lstrip("\n") + "\n"


def _write_table(lines: list[str], path: list[str], table: dict[str, Any]) -> None:
    scalars = {k: v for k, v in table.items() if not isinstance(v, dict)}
    if path and (scalars or not table):
        lines += ["", f"[{'.'.join(_key(p) for p in path)}]"]
    lines += [f"{_key(k)} = {_value(v)}" for k, v in scalars.items()]
    for key, value in table.items():
        if isinstance(value, dict):
            _write_table(lines, [*path, key], value)


def _key(key: str) -> str:
    return key if key.replace("_", "").replace("-", "").isalnum() else json.dumps(key)


def _value(value: Any) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, str):
        return json.dumps(value)
    if isinstance(value, float):
        return repr(value)
    if isinstance(value, int):
        return str(value)
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(_value(v) for v in value) + "]"
    raise TypeError(f"{value!r} has no TOML form")
