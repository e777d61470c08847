"""The one grammar of what a user writes: where a value stands, the one number check, and the one way
to say what is wrong.

Everything a user writes (experiment files, scene files and scene dicts, hall
files, the robot side's configs, the command's numbers) is checked with
:func:`number` and the checks of :mod:`pepper_mj.settings`, and a mistake is
a :class:`SettingError` naming its key path (``scene[0].people[1].height_m``,
``entrance[2].from``, ``run.eval_every``). Read from a file, it is one line,
``FILE:LINE: KEY: why`` (:func:`in_file`, the line found by :func:`line_of`);
in a dict, ``KEY: why``.
"""

from __future__ import annotations

import math
import numbers
import re
import tomllib
from collections.abc import Sequence
from pathlib import Path
from typing import Any

LARGEST_NUMBER = 1e15  # no scene or training number is anywhere near; a 400-digit integer is a mistake
MAX_DEPTH = 32  # no setting or scene nests half as deep


class SettingError(ValueError):
    """A value a user wrote that cannot be used: where it stands (its key path) and why."""

    def __init__(self, path: str, reason: str) -> None:
        super().__init__(f"{path}: {reason}" if path else reason)
        self.path, self.reason = path, reason

    def under(self, prefix: str) -> SettingError:
        """The same mistake, its key path inside ``prefix``."""
        return SettingError(join(prefix, self.path), self.reason)


def shown(text: object) -> str:
    """``text`` as a terminal or a report may show it: a control character (an escape sequence, a newline
    in a name) is written as its escape, so that nothing a user or a peer wrote moves the cursor, paints
    the terminal or splits a one-line message."""
    text = str(text)
    if text.isprintable():
        return text
    return "".join(c if c.isprintable() else repr(c)[1:-1] for c in text)


def join(prefix: str, key: str | int) -> str:
    """``prefix``'s key ``key`` (a name, or an index of a list)."""
    if isinstance(key, int):
        return f"{prefix}[{key}]"
    if not prefix:
        return key
    return f"{prefix}{key}" if key.startswith("[") else f"{prefix}.{key}"


def number(value: Any, path: str, low: float | None = None, high: float | None = None,
           above: float | None = None, integer: bool = False) -> Any:
    """``value`` if it is a finite number (an integer, with ``integer``) of ordinary size within
    ``[low, high]`` and above ``above``; else a :class:`SettingError` at ``path``. numpy's scalars
    count as numbers, booleans do not."""
    kind = "an integer" if integer else "a number"
    if isinstance(value, bool) or type(value).__name__ == "bool_" or not isinstance(value, numbers.Real):
        raise SettingError(path, f"must be {kind}, got {value!r}")
    if integer and not isinstance(value, numbers.Integral):
        raise SettingError(path, f"must be {kind}, got {value!r}")
    if isinstance(value, numbers.Integral) and abs(value) > max(LARGEST_NUMBER, abs(low or 0), abs(high or 0)):
        raise SettingError(path, f"must be a number of ordinary size, got {_size(value)}")  # no float holds it
    if not math.isfinite(value):
        raise SettingError(path, f"must be finite, got {value!r}")
    if (low is not None and value < low) or (high is not None and value > high):
        raise SettingError(path, f"must be {bounds(low, high)}, got {value!r}")
    if above is not None and value <= above:
        raise SettingError(path, f"must be above {above:g}, got {value!r}")
    return value


def _size(value: Any) -> str:
    return f"a {len(str(abs(int(value))))}-digit integer"


def bounds(low: float | None, high: float | None) -> str:
    if high is None:
        return f"at least {low:g}"
    if low is None:
        return f"at most {high:g}"
    return f"within [{low:g}, {high:g}]"


def check_magnitudes(value: Any, where: str) -> None:
    """Refuse numbers no float can hold (a 400-digit TOML integer) and tables or lists nested deeper
    than ``MAX_DEPTH``, naming the key, before any arithmetic overflows or any recursion runs out
    somewhere without a name. (It walks the data with a stack of its own: no recursion here.)"""
    stack = [(value, where, 0)]
    while stack:
        item, at, depth = stack.pop()
        if isinstance(item, (dict, list, tuple)):
            if depth >= MAX_DEPTH:
                raise SettingError(at, f"nests deeper than {MAX_DEPTH} levels")
            children = item.items() if isinstance(item, dict) else enumerate(item)
            stack.extend((child, join(at, key), depth + 1) for key, child in children)
        elif isinstance(item, int) and not isinstance(item, bool) and abs(item) > LARGEST_NUMBER:
            raise SettingError(at, f"must be a number of ordinary size, got {_size(item)}")


def read_toml(file: Path, error: type[ValueError] = ValueError) -> tuple[str, dict[str, Any]]:
    """A TOML file's text and data, every way it can be unreadable an ``error`` naming the file: not
    UTF-8, not TOML, nested deeper than Python's parser reaches or than ``MAX_DEPTH``, or with
    numbers no float holds (then its line and key too)."""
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
        check_magnitudes(data, "")
    except SettingError as exc:
        raise in_file(exc, [(file, text)], error) from None
    return text, data


# -- where a key stands in a file ---------------------------------------------------------------
_HEADER = re.compile(r"^\s*(\[\[?)\s*([A-Za-z0-9_.\-\"' ]+?)\s*\]\]?\s*(#.*)?$")
_KEY = re.compile(r"""^\s*((?:[A-Za-z0-9_\-]+|"[^"]*"|'[^']*')(?:\s*\.\s*(?:[A-Za-z0-9_\-]+|"[^"]*"|'[^']*'))*)\s*=""")
_PART = re.compile(r"""[A-Za-z0-9_\-]+|"([^"]*)"|'([^']*)'""")
_STEP = re.compile(r"\[(\d+)\]|([^.\[\]]+)")


def _names(dotted: str) -> list[str]:
    return [m.group(1) if m.group(1) is not None else m.group(2) if m.group(2) is not None else m.group(0)
            for m in _PART.finditer(dotted)]


def components(path: str) -> list[str | int]:
    """A key path's steps: ``scene[0].people[1].height_m`` is scene, 0, people, 1, height_m."""
    return [int(m.group(1)) if m.group(1) is not None else m.group(2) for m in _STEP.finditer(path)]


def _depth(line: str) -> int:
    """How many brackets and braces a line opens and does not close (strings and comments aside)."""
    text = re.sub(r"\"(?:\\.|[^\"\\])*\"|'[^']*'", "", line).split("#", 1)[0]
    return text.count("[") + text.count("{") - text.count("]") - text.count("}")


def line_of(text: str, path: str) -> tuple[int, bool]:
    """The line of the key at ``path`` in a TOML file's ``text`` (tables, arrays of tables by index,
    dotted keys), and whether it was found; else the line of the deepest table or value that holds
    it (an inline table, a list), or 1."""
    target = tuple(components(path))
    arrays: dict[tuple, int] = {}
    current: tuple = ()
    best, best_depth, open_ = 1, -1, 0
    for number_, line in enumerate(text.splitlines(), start=1):
        if open_ > 0:  # inside a value written over several lines
            open_ += _depth(line)
            continue
        header = _HEADER.match(line)
        if header:
            names = _names(header.group(2))
            prefix: tuple = ()
            for name in names[:-1]:
                prefix = (*prefix, name)
                prefix = (*prefix, arrays[prefix]) if prefix in arrays else prefix
            table = (*prefix, names[-1])
            if header.group(1) == "[[":
                if table == target and best_depth < len(table):  # the list itself: its first table
                    best, best_depth = number_, len(table)
                arrays[table] = arrays.get(table, -1) + 1
                table = (*table, arrays[table])
            current = table
            if target[: len(table)] == table and len(table) > best_depth:
                best, best_depth = number_, len(table)
            continue
        key = _KEY.match(line)
        if key:
            here = (*current, *_names(key.group(1)))
            if here == target:
                return number_, True
            if target[: len(here)] == here and len(here) > best_depth:
                best, best_depth = number_, len(here)
            open_ = _depth(line[key.end():])
    return best, False


def in_file(error: SettingError, sources: Sequence[tuple[Path, str]], cls: type[ValueError] = ValueError
            ) -> ValueError:
    """``error`` as one line naming where it stands, ``FILE:LINE: KEY: why``: in the first of
    ``sources`` (a file and the files it extends, as (path, text)) that writes the key, else the first."""
    found = [(file, *line_of(text, error.path)) for file, text in sources]
    file, line, _ = next((f for f in found if f[2]), found[0])
    return cls(f"{file}:{line}: {error}")
