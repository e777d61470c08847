"""Settings: frozen dataclasses that validate themselves, read from TOML tables and written back.

Every knob of a world, a task, a scene sampler or a training run is a field of
the dataclass that owns it, and its bounds sit beside it (:func:`knob`); the
owner's ``__post_init__`` calls :func:`check`, which checks numbers with
:func:`pepper_mj.checks.number`, as every other reader of what a user writes
does. :func:`from_table` builds an owner from a TOML table (a nested table for
a nested owner) and names the key at fault by its path
(:class:`~pepper_mj.checks.SettingError`); :func:`to_table` writes it back
whole, :func:`changed` only what differs from the defaults (what an
evaluation's header records), and :func:`toml_text` renders tables as a TOML
file.
"""

from __future__ import annotations

import dataclasses
import json
import numbers
import re
import types
import typing
from functools import cache
from typing import Any

from pepper_mj.checks import SettingError, join, number


def knob(default: Any = dataclasses.MISSING, *, low: float | None = None, high: float | None = None,
         above: float | None = None, ordered: bool = False) -> Any:
    """A dataclass field whose value (each element of a tuple) lies in ``[low, high]`` and above
    ``above``; ``ordered``: a ``(low, high)`` pair with low <= high; no ``default``: a table must give it."""
    return dataclasses.field(default=default, metadata={"low": low, "high": high, "above": above,
                                                        "ordered": ordered})


def check(instance: Any) -> None:
    """Refuse a setting of the wrong kind (its declared type), or a number that is not finite or not
    within its knob's bounds, naming it (``Owner.field``)."""
    owner = type(instance).__name__
    hints = _hints(type(instance))
    for f in dataclasses.fields(instance):
        value, where = getattr(instance, f.name), f"{owner}.{f.name}"
        if not _conforms(hints[f.name], value):
            raise SettingError(where, f"must be {_describe(hints[f.name])}, got {value!r}")
        meta = f.metadata
        items = [(f"{where}[{i}]", v) for i, v in enumerate(value)] if isinstance(value, tuple) else [(where, value)]
        for at, item in items:
            if isinstance(item, numbers.Real) and not isinstance(item, bool):
                number(item, at, meta.get("low"), meta.get("high"), meta.get("above"))
        if meta.get("ordered") and not value[0] <= value[1]:
            raise SettingError(where, f"must be (low, high) with low <= high, got {value!r}")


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


def from_table(cls: type, table: Any, where: str = "", checked: bool = False) -> Any:
    """``cls`` built from a TOML table (nested tables for nested dataclasses); an unknown or missing
    key, a value of the wrong kind or one out of bounds is a :class:`SettingError` at its key path
    under ``where``. ``checked``: run :func:`check` on it too (an owner that does not check itself as
    it is made, because it is made often)."""
    if not isinstance(table, dict):
        raise SettingError(where, f"must be a table of keys, got {table!r}")
    known = settable(cls)
    for key in table:
        if key not in known:
            raise SettingError(join(where, str(key)), f"unknown key (known: {', '.join(known)})")
    hints = _hints(cls)
    required = [f.name for f in dataclasses.fields(cls) if f.init and f.default is dataclasses.MISSING
                and f.default_factory is dataclasses.MISSING]
    for key in required:
        if key not in table:
            raise SettingError(join(where, key), "is required")
    values = {key: _convert(hints[key], value, join(where, key)) for key, value in table.items()}
    try:
        made = cls(**values)
        if checked:
            check(made)
    except ValueError as exc:
        raise refusal(exc, cls, where) from None
    return made


def refusal(exc: ValueError, cls: type, where: str) -> SettingError:
    """An owner's own refusal (``Owner.field must ...``, ``Owner needs ...``) at the key path of the
    table it was read from."""
    if isinstance(exc, SettingError) and exc.path.startswith(f"{cls.__name__}."):
        return SettingError(join(where, exc.path.removeprefix(f"{cls.__name__}.")), exc.reason)
    if isinstance(exc, SettingError):
        return exc
    named = re.match(rf"{cls.__name__}\.([\w\[\]]+):? (.*)", str(exc), re.S)
    if named:
        return SettingError(join(where, named.group(1)), named.group(2))
    return SettingError(where, str(exc).removeprefix(f"{cls.__name__} "))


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
        value = value.tolist() if hasattr(value, "tolist") and not isinstance(value, (list, tuple)) else value  # numpy
        if not isinstance(value, (list, tuple)):
            raise SettingError(where, f"must be a list, got {value!r}")
        if len(args) == 2 and args[1] is Ellipsis:
            return tuple(_convert(args[0], v, join(where, i)) for i, v in enumerate(value))
        if len(value) != len(args):
            raise SettingError(where, f"must be a list of {len(args)}, got {value!r}")
        return tuple(_convert(a, v, join(where, i)) for i, (a, v) in enumerate(zip(args, value, strict=True)))
    if kind is float and _conforms(float, value):
        return float(value)
    if kind in (bool, int, float, str):
        if not _conforms(kind, value):
            raise SettingError(where, f"must be {_KIND_NAMES[kind]}, got {value!r}")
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
