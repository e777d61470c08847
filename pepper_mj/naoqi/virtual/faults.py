"""Faults to rehearse before meeting a real robot: ``pepper-mj robot serve --inject SPEC``.

A spec is one or more comma-separated entries ``CALL=KIND[@START][+FOR]``:

- ``CALL`` is a service call, ``ALMotion.wakeUp``, or a method name that only one
  service has (``wakeUp``);
- ``KIND`` is ``fail`` (the call raises; ``fail:MESSAGE`` says what, commas
  and all), ``hang``
  (the call does not return while the fault lasts), ``short`` (a list reply
  loses its last value) or ``nan`` (the first number of the reply is NaN);
- ``@START`` and ``+FOR`` are seconds of wall time (``10``, ``10s``): from when
  serving begins, and for how long (default: at once, until the server stops).

``wakeUp=fail,ALMemory.getListData=hang@10s+5s`` refuses to wake the robot and,
ten seconds in, stalls its memory reads for five. The virtual Pepper applies them
in :meth:`~pepper_mj.naoqi.virtual.robot.VirtualPepper.before_call`.
"""

from __future__ import annotations

import math
import re
import threading
from dataclasses import dataclass
from typing import Any

from pepper_mj.naoqi.virtual.robot import VirtualPepper
from pepper_mj.naoqi.virtual.services import services

KINDS = ("fail", "hang", "short", "nan")
ENTRY = re.compile(r"^(?P<call>[A-Za-z_][\w.]*)=(?P<kind>[a-z]+)(?::(?P<message>[^@+]*))?"
                   r"(?:@(?P<start>[0-9.]+)s?)?(?:\+(?P<last>[0-9.]+)s?)?$")

NEXT_ENTRY = re.compile(r",\s*(?=[A-Za-z_][\w.]*=)")
"""Entries are split at a comma that starts the next CALL=: a fail's MESSAGE may hold commas."""


@dataclass(frozen=True)
class Fault:
    """One injected fault: which call, what it does, when it starts and how long it lasts (seconds)."""

    call: str
    kind: str
    message: str = "injected failure"
    start_s: float = 0.0
    last_s: float = math.inf


def parse_faults(spec: str, robot: VirtualPepper) -> list[Fault]:
    """The faults of ``--inject SPEC``; a ``ValueError`` naming the entry at fault otherwise."""
    methods = _methods(robot)
    faults = []
    for entry in (part.strip() for part in NEXT_ENTRY.split(spec)):
        match = ENTRY.match(entry)
        if match is None:
            raise ValueError(f"--inject {entry!r}: write CALL=KIND[@START][+FOR], KIND one of {', '.join(KINDS)}, "
                             "seconds for START and FOR (as in wakeUp=fail,getListData=hang@10s+5s)")
        kind = match["kind"]
        if kind not in KINDS:
            raise ValueError(f"--inject {entry!r}: unknown kind {kind!r} (use {', '.join(KINDS)})")
        if match["message"] is not None and kind != "fail":
            raise ValueError(f"--inject {entry!r}: only fail takes a :MESSAGE")
        start, last = (_seconds(match[k], entry) for k in ("start", "last"))
        faults.append(Fault(_call(match["call"], methods, entry), kind, match["message"] or "injected failure",
                            start if start is not None else 0.0, last if last is not None else math.inf))
    return faults


def _seconds(text: str | None, entry: str) -> float | None:
    if text is None:
        return None
    try:
        value = float(text)
    except ValueError:
        raise ValueError(f"--inject {entry!r}: {text!r} is not a number of seconds") from None
    if not 0.0 <= value <= 1e8:
        raise ValueError(f"--inject {entry!r}: seconds must be within 0..1e8, got {text}")
    return value


def _methods(robot: VirtualPepper) -> dict[str, list[str]]:
    """Each public method name of the virtual Pepper's services, with the services that have it."""
    table: dict[str, list[str]] = {}
    for name, service in services(robot).items():
        for attr in dir(type(service)):
            if not attr.startswith("_") and callable(getattr(type(service), attr)):
                table.setdefault(attr, []).append(name)
    return table


def _call(call: str, methods: dict[str, list[str]], entry: str) -> str:
    """``Service.method`` for a call named whole or by a method only one service has."""
    service, _, method = call.rpartition(".")
    owners = methods.get(method, [])
    if service:
        if service not in owners:
            raise ValueError(f"--inject {entry!r}: the virtual Pepper has no {call}")
        return call
    if len(owners) != 1:
        where = f"is a method of {', '.join(owners)}: name it as SERVICE.{method}" if owners else "is no method"
        raise ValueError(f"--inject {entry!r}: {method} {where}")
    return f"{owners[0]}.{method}"


def short(reply: Any) -> Any:
    """A list reply without its last value."""
    return list(reply)[:-1] if isinstance(reply, (list, tuple)) else reply


def nan(reply: Any) -> Any:
    """The reply with its first number replaced by NaN (searched depth first)."""
    done = [False]

    def swap(value: Any) -> Any:
        if done[0]:
            return value
        if isinstance(value, (int, float)) and not isinstance(value, bool):
            done[0] = True
            return math.nan
        if isinstance(value, (list, tuple)):
            return [swap(v) for v in value]
        return value

    return swap(reply)


TAMPER = {"short": short, "nan": nan}


def schedule(faults: list[Fault], robot: VirtualPepper) -> list[threading.Timer]:
    """Start and end each fault on the robot at its times; returns the timers (cancel them to stop)."""
    timers = []
    for fault in faults:
        timers.append(threading.Timer(fault.start_s, _begin, (fault, robot)))
        if math.isfinite(fault.last_s):
            timers.append(threading.Timer(fault.start_s + fault.last_s, _end, (fault, robot)))
    for timer in timers:
        timer.daemon = True
        timer.start()
    return timers


def _begin(fault: Fault, robot: VirtualPepper) -> None:
    if fault.kind == "fail":
        robot.failures[fault.call] = fault.message
    elif fault.kind == "hang":
        robot.hangs.add(fault.call)
    else:
        robot.tampered[fault.call] = TAMPER[fault.kind]


def _end(fault: Fault, robot: VirtualPepper) -> None:
    robot.failures.pop(fault.call, None)
    robot.hangs.discard(fault.call)
    robot.tampered.pop(fault.call, None)
