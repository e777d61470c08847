"""A Pepper (real or virtual) over libqi: the Robot protocol on NAOqi 2.5 and 2.9.

Reads poll ``ALMemory.getListData`` (NAOqi 2.5 with Python 3 ``qi`` is
reported to fail on memory subscribers; polling works on both versions):
SoundLocated, FaceDetected, PeopleDetected, the front sonar, and the
MoveFailed and fall keys; the body's heading comes from
``ALMotion.getRobotPosition``. Sound readings go into the same
:class:`~pepper_mj.observation.SoundHold` the MuJoCo world uses, as bearings
in the odometry frame, so turning the body changes theta as on the robot;
the held sound is dropped after INTERACT and RESET (the stimulus is
consumed) and ``sound_hold_s`` of robot time after its last reading.

Commands: head steps through ``setAngles`` at ``head_speed_fraction``,
clamped to the joint ranges, then a short wait until the head is there; base steps through ``moveTo(0, 0, theta)``;
RESET is ``goToPosture("StandInit")`` and a turn back to the heading the
episode started at; INTERACT is ``ALAnimatedSpeech.say`` with a wave.

Credentials for ``tcps://`` (NAOqi 2.9) come from ``PEPPER_USER`` (default
``nao``) and ``PEPPER_PASSWORD``, or a prompt; they are never logged.
"""

from __future__ import annotations

import getpass
import logging
import math
import os
import sys
import time
from dataclasses import dataclass
from typing import Any
from urllib.parse import urlsplit

from pepper_mj import spec
from pepper_mj.actions import Action, joint_step
from pepper_mj.naoqi import keys
from pepper_mj.naoqi.percepts import (
    body_angles,
    face_angles,
    malformed_keys,
    sonar_m,
    sound_bearing_deg,
    timestamp_s,
)
from pepper_mj.naoqi.qi_session import close_session
from pepper_mj.naoqi.robot import Disconnected, Reading, Robot, RobotError
from pepper_mj.observation import SoundHold, sensed_state

log = logging.getLogger("pepper_mj.robot")
CLIENT_NAME = "pepper_mj"
READ_KEYS = (*keys.PERCEPT_KEYS, *keys.HALT_KEYS)
HEAD_SETTLED_RAD = spec.rad(0.5)
HEAD_RANGE_RAD = {
    "HeadYaw": (-spec.HEAD_YAW_LIMIT_RAD, spec.HEAD_YAW_LIMIT_RAD),
    "HeadPitch": (spec.HEAD_PITCH_MIN_RAD, spec.HEAD_PITCH_MAX_RAD),
}


@dataclass(frozen=True)
class QiRobotConfig:
    head_speed_fraction: float = spec.HEAD_SPEED_FRACTION
    """ALMotion.setAngles' fractionMaxSpeed for head steps (the MuJoCo world uses the same)."""
    greeting: str = (
        "^start(animations/Stand/Gestures/Hey_1) Hello! Nice to meet you. ^wait(animations/Stand/Gestures/Hey_1)"
    )
    """What INTERACT says, with ALAnimatedSpeech's animation tags."""
    sound_hold_s: float = 15.0
    """A held sound reading expires after this long (robot clock)."""
    head_settle_timeout_s: float = 0.3
    """Longest wait for the head to reach a step's target (1 deg at 0.15 of its speed takes ~20 ms)."""
    motion_timeout_s: float = 10.0
    """Longest wait for a blocking motion (moveTo, goToPosture, say)."""
    force: bool = False
    """Move even when external collision protection is off."""


class _UserPassword:
    """NAOqi 2.9's client authenticator: sends user and token once."""

    def __init__(self, user: str, password: str) -> None:
        self._data = {"user": user, "token": password}

    def initialAuthData(self) -> dict[str, str]:
        return self._data

    def _processAuth(self, data: Any) -> dict[str, str]:
        return {}


class _UserPasswordFactory:
    def __init__(self, user: str, password: str) -> None:
        self._user, self._password = user, password

    def newAuthenticator(self) -> _UserPassword:
        return _UserPassword(self._user, self._password)

    def authVersionMajor(self) -> int:
        return 1

    def authVersionMinor(self) -> int:
        return 0


def check_url(url: str) -> str:
    """A qi URL without credentials in it: ``tcp://host:port`` or ``tcps://host:port``."""
    parts = urlsplit(url)
    if parts.scheme not in ("tcp", "tcps") or not parts.hostname:
        raise RobotError(f"robot URL must look like tcp://HOST:9559 (NAOqi 2.5) or tcps://HOST:9503 (2.9), got {url!r}")
    if parts.username or parts.password:
        raise RobotError("put no credentials in the robot URL: use PEPPER_USER and PEPPER_PASSWORD")
    try:
        port = parts.port
    except ValueError:
        port = None
    if port is None:
        raise RobotError(f"robot URL needs a port (9559 for tcp, 9503 for tcps), got {url!r}")
    return url


def credentials(interactive: bool | None = None) -> tuple[str, str]:
    """User and password for tcps, from the environment or a prompt (never echoed, never logged)."""
    user = os.environ.get("PEPPER_USER", "nao")
    password = os.environ.get("PEPPER_PASSWORD")
    if password is None:
        if not (sys.stdin.isatty() if interactive is None else interactive):
            raise RobotError("tcps:// needs a password: set PEPPER_PASSWORD (and PEPPER_USER, default nao)")
        try:
            password = getpass.getpass(f"password for {user} on the robot: ")
        except (EOFError, KeyboardInterrupt):  # Ctrl-D or Ctrl-C at the prompt
            raise RobotError("no password given; nothing was sent to the robot") from None
    return user, password


def _reason(err: BaseException) -> str:
    """The robot's own message in a qi error: the text before the remote traceback ("At: file(line)"),
    without the remote exception's type name."""
    lines = [line.strip() for line in str(err).strip().splitlines()]
    if "At:" in lines:
        lines = lines[: lines.index("At:")]
    lines = [line for line in lines if line]
    if not lines:
        return type(err).__name__
    return lines[-1].removeprefix("RuntimeError: ")


class QiRobot(Robot):
    """The Robot protocol over a qi session."""

    def __init__(self, url: str, config: QiRobotConfig | None = None, interactive: bool | None = None) -> None:
        self.url = check_url(url)
        self.config = config or QiRobotConfig()
        self._interactive = interactive
        self._secure = self.url.startswith("tcps://")
        self._credentials = credentials(interactive) if self._secure else None
        self._session: Any = None
        self._s: dict[str, Any] = {}
        self._restore: dict[str, Any] = {}
        self._halt_baseline: list[Any] = []
        self._head = {"HeadYaw": 0.0, "HeadPitch": 0.0}
        self._start_heading = 0.0  # degrees, odometry frame
        self._heading = 0.0
        self._sound = SoundHold()
        self._sound_floor = -math.inf
        self._last_sound_stamp: float | None = None
        self._newest_stamp: float | None = None

    # -- connection ---------------------------------------------------------------------
    def connect(self) -> None:
        """Connect, check the safety state, quiet Autonomous Life and BasicAwareness, stand up."""
        import qi

        session = qi.Session()
        if self._credentials is not None:
            session.setClientAuthenticatorFactory(_UserPasswordFactory(*self._credentials))
        try:
            session.connect(self.url)
        except RuntimeError as err:
            raise Disconnected(f"cannot connect to {self.url}: {_reason(err)}") from None
        self._session = session
        names = ("ALMotion", "ALMemory", "ALRobotPosture", "ALAnimatedSpeech", "ALAutonomousLife", "ALBasicAwareness")
        self._s = {name: self._call(session.service, name) for name in (*names, *keys.EXTRACTORS)}
        motion, memory = self._s["ALMotion"], self._s["ALMemory"]
        if not self._call(motion.getExternalCollisionProtectionEnabled, "All") and not self.config.force:
            self._drop_session()
            raise RobotError("external collision protection is off on the robot; turn it on, or pass --force")
        if "life" not in self._restore:  # on a reconnect, keep what was there before we first came
            self._restore["life"] = self._call(self._s["ALAutonomousLife"].getState)
            self._restore["awareness"] = self._awareness(None)
        self._call(self._s["ALAutonomousLife"].setState, "disabled")
        self._awareness(False)
        for name in keys.EXTRACTORS:
            self._call(self._s[name].subscribe, CLIENT_NAME)
        present = self._call(memory.getDataListName)
        for key in keys.HALT_KEYS:
            if key not in present:
                self._call(memory.insertData, key, 0)
        self._halt_baseline = self._call(memory.getListData, list(keys.HALT_KEYS))
        self._call(motion.wakeUp)
        self._call(self._s["ALRobotPosture"].goToPosture, "StandInit", 0.5)
        self._head = {"HeadYaw": 0.0, "HeadPitch": 0.0}
        self._heading = self._start_heading = self._odometry()
        self._forget_sound()
        log.info("connected to %s; Autonomous Life was %r", self.url, self._restore["life"])

    def _awareness(self, enable: bool | None) -> Any:
        """Query (None) or set BasicAwareness, with NAOqi 2.9's or 2.5's method names."""
        awareness = self._s["ALBasicAwareness"]
        try:
            if enable is None:
                return self._call(awareness.isEnabled)
            return self._call(awareness.setEnabled, enable)
        except (AttributeError, RobotError):
            if enable is None:
                return self._call(awareness.isAwarenessRunning)
            return self._call(awareness.startAwareness if enable else awareness.stopAwareness)

    def close(self) -> None:
        """Stop, head to neutral, unsubscribe, give Life and BasicAwareness back; never raises."""
        if self._session is None:
            return
        steps = [
            ("stopMove", lambda: self._s["ALMotion"].stopMove()),
            ("head to neutral", lambda: self._s["ALMotion"].setAngles(list(keys.HEAD_JOINTS), [0.0, 0.0], 0.1)),
            *[(f"unsubscribe {n}", lambda n=n: self._s[n].unsubscribe(CLIENT_NAME)) for n in keys.EXTRACTORS],
        ]
        if "awareness" in self._restore:
            steps.append(("BasicAwareness", lambda: self._awareness(bool(self._restore["awareness"]))))
        if "life" in self._restore:
            steps.append(("Autonomous Life", lambda: self._s["ALAutonomousLife"].setState(self._restore["life"])))
        for what, step in steps:
            try:
                step()
            except Exception as err:  # closing must go on whatever fails
                log.warning("on close, %s failed: %s", what, _reason(err))
        self._drop_session()

    def reconnect(self) -> None:
        self._drop_session()
        self.connect()

    def _drop_session(self) -> None:
        if self._session is not None:
            close_session(self._session)
        self._session = None

    def _error(self, err: RuntimeError) -> RobotError:
        if self._session is None or not self._session.isConnected():
            return Disconnected(f"lost the robot: {_reason(err)}")
        return RobotError(_reason(err))

    def _call(self, method: Any, *args: Any, **kwargs: Any) -> Any:
        try:
            return method(*args, **kwargs)
        except RuntimeError as err:
            raise self._error(err) from None

    # -- percepts -----------------------------------------------------------------------
    def _odometry(self) -> float:
        """The body's heading in the odometry frame, degrees (a fault, not a guess, when it is not a number)."""
        position = self._call(self._s["ALMotion"].getRobotPosition, True)
        try:
            heading = float(position[2])
        except (TypeError, ValueError, IndexError):
            heading = math.nan
        if not math.isfinite(heading):
            raise RobotError(f"ALMotion.getRobotPosition answered {position!r}: no finite heading")
        return spec.deg(heading)

    def read(self) -> Reading:
        reply = self._call(self._s["ALMemory"].getListData, list(READ_KEYS))
        if not isinstance(reply, (list, tuple)) or len(reply) != len(READ_KEYS):
            count = len(reply) if isinstance(reply, (list, tuple)) else type(reply).__name__
            raise RobotError(f"ALMemory.getListData answered {count} values for {len(READ_KEYS)} keys")
        values = dict(zip(READ_KEYS, reply, strict=True))
        self._heading = self._odometry()
        faults = malformed_keys(values)
        for key in faults:
            values[key] = None
        stamps = [timestamp_s(values[k]) for k in (keys.SOUND_LOCATED, keys.FACE_DETECTED, keys.PEOPLE_DETECTED)]
        self._newest_stamp = max((s for s in (*stamps, self._newest_stamp) if s is not None), default=None)
        self._hold_sound(values[keys.SOUND_LOCATED], stamps[0])
        obs = sensed_state(
            face_angles(values[keys.FACE_DETECTED]),
            body_angles(values[keys.PEOPLE_DETECTED]),
            self._sound.body_bearing_deg(self._heading),
            sonar_m(values[keys.SONAR_FRONT]),
        )
        changed = [(k, values[k]) for k, before in zip(keys.HALT_KEYS, self._halt_baseline, strict=True)
                   if values[k] != before]
        halt = f"{changed[0][0]} changed to {changed[0][1]!r}" if changed else None
        return Reading(obs, self._newest_stamp, [f"malformed {k}" for k in faults], halt)

    def _hold_sound(self, value: Any, stamp: float | None) -> None:
        if stamp is not None and stamp != self._last_sound_stamp and stamp > self._sound_floor:
            self._last_sound_stamp = stamp
            relative = sound_bearing_deg(value)
            if relative is not None:
                self._sound.add(stamp, relative + self._heading)
        last = self._sound.last_s
        if last is not None and self._newest_stamp is not None and self._newest_stamp - last > self.config.sound_hold_s:
            self._sound.clear()

    def _forget_sound(self) -> None:
        self._sound.clear()
        self._sound_floor = self._newest_stamp if self._newest_stamp is not None else -math.inf

    # -- commands -----------------------------------------------------------------------
    def execute(self, action: Action) -> float | None:
        """Send the action; returns the ``time.perf_counter()`` at which its command went out."""
        motion = self._s["ALMotion"]
        if action is Action.WAIT:
            return None
        step_of = joint_step(action)
        if step_of is not None and step_of[0] in keys.HEAD_JOINTS:
            joint, step = step_of
            low, high = HEAD_RANGE_RAD[joint]
            self._head[joint] = min(max(self._head[joint] + step, low), high)
            fraction = min(max(self.config.head_speed_fraction, 0.01), 1.0)
            targets = [self._head[j] for j in keys.HEAD_JOINTS]
            self._call(motion.setAngles, list(keys.HEAD_JOINTS), targets, fraction)
            sent = time.perf_counter()
            self._settle_head(targets)
            return sent
        if step_of is not None:  # the base: BaseYaw stands for the omni base's rotation
            return self._wait(self._call(motion.moveTo, 0.0, 0.0, step_of[1], _async=True))
        if action is Action.RESET:
            sent = self._wait(self._call(self._s["ALRobotPosture"].goToPosture, "StandInit", 0.5, _async=True))
            back = spec.rad(spec.wrap_deg(self._start_heading - self._odometry()))
            if abs(back) > 1e-3:
                self._wait(self._call(motion.moveTo, 0.0, 0.0, back, _async=True))
        else:  # INTERACT
            sent = self._wait(self._call(self._s["ALAnimatedSpeech"].say, self.config.greeting, _async=True))
        self._forget_sound()
        self._start_heading = self._odometry()
        # the posture and the speech animation moved the head: steps go on from where it is now
        commanded = self._call(motion.getAngles, list(keys.HEAD_JOINTS), False)
        self._head = dict(zip(keys.HEAD_JOINTS, (float(a) for a in commanded), strict=True))
        return sent

    def _settle_head(self, targets: list[float]) -> None:
        """Wait (briefly) until the head reaches its targets, so that the next percept is taken
        after the step, as in the worlds the policy was trained and validated in."""
        deadline = time.monotonic() + self.config.head_settle_timeout_s
        while time.monotonic() < deadline:
            angles = self._call(self._s["ALMotion"].getAngles, list(keys.HEAD_JOINTS), True)
            if max(abs(a - t) for a, t in zip(angles, targets, strict=True)) < HEAD_SETTLED_RAD:
                return
            time.sleep(0.005)

    def _wait(self, future: Any) -> float:
        sent = time.perf_counter()
        try:
            future.value(int(self.config.motion_timeout_s * 1000))
        except RuntimeError as err:
            raise self._error(err) from None
        return sent

    def stop(self) -> None:
        self._call(self._s["ALMotion"].stopMove)
