"""NAOqi's services on a qi standalone session, backed by a :class:`VirtualPepper`.

The services carry NAOqi's names, methods and data formats (ALMotion,
ALMemory, the perception extractors, speech, posture, Autonomous Life,
BasicAwareness), so a client written for a real Pepper runs against them
unchanged over the real qi protocol. They validate their arguments as NAOqi
does and act through the robot's public methods, under its lock. Every call
passes through the robot's fault injection first (:meth:`VirtualPepper.before_call`:
raise, hang) and its reply through ``tampered``, for tests of the bridge.
"""

from __future__ import annotations

import functools
import logging
import math
import threading
from collections.abc import Callable
from typing import Any
from urllib.parse import urlsplit

from pepper_mj import pepper
from pepper_mj.naoqi import keys
from pepper_mj.naoqi.virtual.robot import VirtualPepper
from pepper_mj.worlds.pepper_sim import JOINTS, MAX_SPEED_RAD_S

log = logging.getLogger("pepper_mj.virtual")
HEAD_LIMITS = {
    "HeadYaw": [-pepper.HEAD_YAW_LIMIT_RAD, pepper.HEAD_YAW_LIMIT_RAD, pepper.HEAD_YAW_MAX_SPEED_RAD_S,
                pepper.HEAD_JOINT_MAX_TORQUE_NM],
    "HeadPitch": [pepper.HEAD_PITCH_MIN_RAD, pepper.HEAD_PITCH_MAX_RAD, pepper.HEAD_PITCH_MAX_SPEED_RAD_S,
                  pepper.HEAD_JOINT_MAX_TORQUE_NM],
}


def _same(reply: Any) -> Any:
    return reply


def _service(cls: type) -> type:
    """Route each public method of a service class through the robot's fault injection; the call
    is named ``"<service>.<method>"`` after the instance's ``_name``. A call injected to hang is
    answered later through a qi future, from a thread of its own: it stalls only itself, never the
    other calls of its service nor libqi's threads."""

    def faulty(method: Callable[..., Any]) -> Callable[..., Any]:
        @functools.wraps(method)  # qi reads the signature through __wrapped__
        def call(self: Any, *args: Any, **kwargs: Any) -> Any:
            name = f"{self._name}.{method.__name__}"

            def reply() -> Any:
                return self._r.tampered.get(name, _same)(method(self, *args, **kwargs))

            if self._r.before_call(name):
                return _later(lambda: (self._r.after_hang(name), reply())[1])
            return reply()

        return call

    for attr, value in list(vars(cls).items()):
        if callable(value) and not attr.startswith("_"):
            setattr(cls, attr, faulty(value))
    return cls


def _later(answer: Callable[[], Any]) -> Any:
    """A qi future of ``answer()``, computed on a thread of its own (qi sends the reply when it is set)."""
    import qi

    promise = qi.Promise()

    def run() -> None:
        try:
            promise.setValue(answer())
        except Exception as err:  # the call's own failure, as its reply
            promise.setError(str(err))

    threading.Thread(target=run, name="virtual-pepper-hang", daemon=True).start()
    return promise.future()


def _names(names: Any) -> list[str]:
    """ALMotion's joint argument: a name, a list of names, or the chain name "Head"."""
    listed = [names] if isinstance(names, str) else list(names)
    out: list[str] = []
    for name in listed:
        if name == "Head":
            out.extend(keys.HEAD_JOINTS)
        elif name in keys.HEAD_JOINTS:
            out.append(name)
        else:
            raise RuntimeError(f"ALMotion: unknown joint or chain {name!r} (the virtual Pepper has {keys.HEAD_JOINTS})")
    return out


def _floats(values: Any, count: int) -> list[float]:
    listed = [values] if isinstance(values, (int, float)) else list(values)
    if len(listed) == 1 and count > 1:
        listed = listed * count
    if len(listed) != count or not all(isinstance(v, (int, float)) and math.isfinite(v) for v in listed):
        raise RuntimeError(f"ALMotion: expected {count} finite angle(s), got {values!r}")
    return [float(v) for v in listed]


@_service
class ALMotion:
    _name = "ALMotion"

    def __init__(self, robot: VirtualPepper) -> None:
        self._r = robot

    def wakeUp(self) -> None:
        with self._r.lock:
            self._r.awake = True

    def rest(self) -> None:
        with self._r.lock:
            self._r.rest()

    def robotIsWakeUp(self) -> bool:
        return self._r.awake

    def setAngles(self, names: Any, angles: Any, fractionMaxSpeed: float) -> None:
        joints = _names(names)
        targets = _floats(angles, len(joints))
        fraction = min(max(float(fractionMaxSpeed), 0.01), 1.0)
        with self._r.lock:
            if not self._r.command("setAngles"):
                return
            for joint, target in zip(joints, targets, strict=True):
                self._r.sim.set_joint_target(joint, target, fraction * MAX_SPEED_RAD_S[joint])

    def angleInterpolationWithSpeed(self, names: Any, targetAngles: Any, maxSpeedFraction: float) -> None:
        self.setAngles(names, targetAngles, maxSpeedFraction)
        self._r.wait_settled(5.0)

    def getAngles(self, names: Any, useSensors: bool) -> list[float]:
        joints = _names(names)
        with self._r.lock:
            sim = self._r.sim
            values = sim.joint_angles() if useSensors else sim.joint_targets()
            return [float(values[JOINTS.index(j)]) for j in joints]

    def getLimits(self, name: str) -> list[list[float]]:
        return [HEAD_LIMITS[j] for j in _names(name)]

    def moveTo(self, x: float, y: float, theta: float) -> bool:
        """Blocking, as NAOqi's: turn the base by ``theta`` (the virtual base does not translate)."""
        values = _floats([x, y, theta], 3)
        with self._r.lock:
            if not self._r.command("moveTo"):
                return False
            if abs(values[0]) > 1e-6 or abs(values[1]) > 1e-6:
                log.warning("moveTo: the virtual base only rotates; x=%.3f y=%.3f ignored", values[0], values[1])
            sim = self._r.sim
            sim.set_joint_target("BaseYaw", sim.joint_targets()[0] + values[2], pepper.BASE_ANGULAR_SPEED_DEFAULT_RAD_S)
        return self._r.wait_settled(10.0)

    def move(self, x: float, y: float, theta: float) -> None:
        values = _floats([x, y, theta], 3)
        with self._r.lock:
            if self._r.command("move"):
                self._r.set_base_velocity(values[2])

    def stopMove(self) -> None:
        with self._r.lock:
            self._r.stop_base()

    def moveIsActive(self) -> bool:
        with self._r.lock:
            return self._r.base_moving or not self._r.sim.settled()

    def getRobotPosition(self, useSensors: bool) -> list[float]:
        with self._r.lock:
            sim = self._r.sim
            base = (sim.joint_angles() if useSensors else sim.joint_targets())[0]
        return [0.0, 0.0, float(base)]

    def getExternalCollisionProtectionEnabled(self, name: str) -> bool:
        return self._r.collision_protection

    def setExternalCollisionProtectionEnabled(self, name: str, enable: bool) -> None:
        self._r.collision_protection = bool(enable)


class _MemorySubscriber:
    def __init__(self, signal: Any) -> None:
        self.signal = signal


@_service
class ALMemory:
    _name = "ALMemory"

    def __init__(self, robot: VirtualPepper) -> None:
        self._r = robot
        self._subscribers: dict[str, _MemorySubscriber] = {}

    def getData(self, key: str) -> Any:
        self._r.delay_memory()
        with self._r.lock:
            if key not in self._r.memory:
                raise RuntimeError(f"ALMemory.getData: no data for key {key!r}")
            return self._r.memory[key]

    def getListData(self, keyList: list[str]) -> list[Any]:
        self._r.delay_memory()
        with self._r.lock:
            return [self._r.memory.get(k) for k in keyList]

    def insertData(self, key: str, value: Any) -> None:
        with self._r.lock:
            self._r.insert(key, value)

    def raiseEvent(self, name: str, value: Any) -> None:
        self.insertData(name, value)

    def getDataListName(self) -> list[str]:
        with self._r.lock:
            return sorted(self._r.memory)

    def subscriber(self, eventName: str) -> _MemorySubscriber:
        import qi

        with self._r.lock:
            if eventName not in self._subscribers:
                signal = qi.Signal()
                self._r.connect_signal(eventName, signal)
                self._subscribers[eventName] = _MemorySubscriber(signal)
            return self._subscribers[eventName]


@_service
class _Extractor:
    """ALSoundLocalization, ALFaceDetection, ALPeoplePerception, ALSonar: publish while subscribed."""

    def __init__(self, robot: VirtualPepper, name: str) -> None:
        self._r = robot
        self._name = name

    def subscribe(self, name: str, *args: Any) -> None:
        with self._r.lock:
            self._r.subscribers[self._name].add(name)

    def unsubscribe(self, name: str) -> None:
        with self._r.lock:
            self._r.subscribers[self._name].discard(name)

    def getSubscribersInfo(self) -> list[list[Any]]:
        return [[n, 0, 0.0] for n in sorted(self._r.subscribers[self._name])]

    def setParameter(self, name: str, value: Any) -> None:
        log.info("%s.setParameter(%s, %r)", self._name, name, value)


@_service
class _Speech:
    """ALTextToSpeech and ALAnimatedSpeech: ``say`` is recorded; animated speech also waves."""

    def __init__(self, robot: VirtualPepper, animated: bool) -> None:
        self._r = robot
        self._animated = animated
        self._name = "ALAnimatedSpeech" if animated else "ALTextToSpeech"

    def say(self, text: str, *configuration: Any) -> None:
        with self._r.lock:
            seconds = self._r.say(str(text), self._animated)
            end = self._r.now() + seconds
        self._r.wait_until(lambda: self._r.now() >= end, seconds + 1.0)


@_service
class ALRobotPosture:
    _name = "ALRobotPosture"

    def __init__(self, robot: VirtualPepper) -> None:
        self._r = robot

    def goToPosture(self, postureName: str, maxSpeedFraction: float) -> bool:
        if postureName not in keys.STAND_POSTURES:
            raise RuntimeError(f"ALRobotPosture: the virtual Pepper knows {keys.STAND_POSTURES}, not {postureName!r}")
        with self._r.lock:
            if not self._r.command("goToPosture"):
                return False
            self._r.stand_up()
        return self._r.wait_settled(5.0)

    def getPosture(self) -> str:
        return "StandInit" if self._r.awake else "Crouch"


@_service
class ALAutonomousLife:
    _name = "ALAutonomousLife"

    def __init__(self, robot: VirtualPepper) -> None:
        self._r = robot

    def getState(self) -> str:
        return self._r.life_state

    def setState(self, state: str) -> None:
        if state not in keys.LIFE_STATES:
            raise RuntimeError(f"ALAutonomousLife.setState: unknown state {state!r}")
        with self._r.lock:
            self._r.life_state = state
            if state == "disabled":
                self._r.awake = False  # as on Pepper: disabling Life leaves the robot resting


@_service
class ALBasicAwareness:
    _name = "ALBasicAwareness"

    def __init__(self, robot: VirtualPepper) -> None:
        self._r = robot

    def setEnabled(self, enabled: bool) -> None:
        self._r.awareness = bool(enabled)

    def isEnabled(self) -> bool:
        return self._r.awareness

    # NAOqi 2.5's names
    def startAwareness(self) -> None:
        self._r.awareness = True

    def stopAwareness(self) -> None:
        self._r.awareness = False

    def isAwarenessRunning(self) -> bool:
        return self._r.awareness


def services(robot: VirtualPepper) -> dict[str, object]:
    """The service objects by NAOqi name."""
    table: dict[str, object] = {
        "ALMotion": ALMotion(robot),
        "ALMemory": ALMemory(robot),
        "ALTextToSpeech": _Speech(robot, animated=False),
        "ALAnimatedSpeech": _Speech(robot, animated=True),
        "ALRobotPosture": ALRobotPosture(robot),
        "ALAutonomousLife": ALAutonomousLife(robot),
        "ALBasicAwareness": ALBasicAwareness(robot),
    }
    table.update({name: _Extractor(robot, name) for name in keys.EXTRACTORS})
    return table


def serve(robot: VirtualPepper, listen_url: str) -> Any:
    """Host ``robot`` on a qi standalone session listening at ``listen_url``; returns the session."""
    import qi

    parts = urlsplit(listen_url)
    try:
        port = parts.port
    except ValueError:
        port = None
    if parts.scheme not in ("tcp", "tcps") or not parts.hostname or port is None:
        raise ValueError(f"--listen must be tcp://HOST:PORT with a port 0..65535 (0: any free one), got {listen_url!r}")
    if ":" in parts.hostname:
        raise ValueError(f"--listen: IPv6 addresses are not supported (libqi takes IPv4 addresses and host names), "
                         f"got {listen_url!r}")
    session = qi.Session()
    try:
        session.listenStandalone(listen_url)
    except RuntimeError as err:
        reason = str(err).strip().splitlines()[-1].split(" [")[0]  # drop libqi's source location
        raise ValueError(f"cannot listen on {listen_url}: {reason}") from None
    for name, service in services(robot).items():
        qi.multiThreaded()(type(service))  # one call may wait (a blocking motion, a hang) while others are answered
        session.registerService(name, service)
    return session
