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
clamped to the joint ranges, then a short wait until the head is there; base steps
through ``moveTo(0, 0, theta)``;
RESET is ``goToPosture("StandInit")`` and a turn back to the post (the run's
start heading); INTERACT is ``ALAnimatedSpeech.say`` with a wave, then the head
ahead and the same turn: each episode starts at home, each stimulus here too.

Every call has a deadline (``call_timeout_s``, ``motion_timeout_s`` for the
blocking motions and speech) and is cut short when the run ends (the
``interrupt`` event: a signal, ``--max-seconds``): calls go out as qi futures
and are waited on in short slices (:mod:`pepper_mj.naoqi.qi_link`). A call
past its deadline raises :class:`~pepper_mj.service.robot.Stalled`. The URL, the credentials of
``tcps://`` and the check of the peer before libqi sees it are
:mod:`pepper_mj.naoqi.reach`'s.
"""

from __future__ import annotations

import logging
import math
import threading
import time
from dataclasses import dataclass
from typing import Any

from pepper_mj import pepper, settings
from pepper_mj.actions import Action, joint_step
from pepper_mj.checks import SettingError
from pepper_mj.naoqi import claim, keys
from pepper_mj.naoqi.percepts import (
    face_angles,
    floor_position,
    malformed_keys,
    nearest_body,
    own_body_sound,
    person_position_key,
    sonar_m,
    sound_bearing_deg,
    speech_detected,
    timestamp_s,
)
from pepper_mj.naoqi.qi_link import QiLink
from pepper_mj.naoqi.qi_session import error_reason
from pepper_mj.naoqi.reach import POLL_S, check_peer, check_url, credentials
from pepper_mj.observation import SOUND_HOLD_S, BodyMotion, SoundHold, sensed_state
from pepper_mj.service.robot import Disconnected, Interrupted, Reading, Robot, RobotError, Stalled, TakenOver

log = logging.getLogger("pepper_mj.robot")
knob = settings.knob
CLIENT_NAME = "pepper_mj"
READ_KEYS = (*keys.PERCEPT_KEYS, *keys.HALT_KEYS)
HEAD_SETTLED_RAD = pepper.rad(0.5)
HEAD_RANGE_RAD = {
    "HeadYaw": (-pepper.HEAD_YAW_LIMIT_RAD, pepper.HEAD_YAW_LIMIT_RAD),
    "HeadPitch": (pepper.HEAD_PITCH_MIN_RAD, pepper.HEAD_PITCH_MAX_RAD),
}
VOICE_EXTRACTOR = "ALSpeechRecognition"
"""Its SpeechDetected key is the voice cue; a robot whose recogniser will not start still runs, without it."""


@dataclass(frozen=True)
class QiRobotConfig:
    head_speed_fraction: float = knob(pepper.HEAD_SPEED_FRACTION, above=0.0, high=1.0)
    """ALMotion.setAngles' fractionMaxSpeed for head steps (the MuJoCo world uses the same)."""
    greeting: str = (
        "^start(animations/Stand/Gestures/Hey_1) Hello! Nice to meet you. ^wait(animations/Stand/Gestures/Hey_1)"
    )
    """What INTERACT says, with ALAnimatedSpeech's animation tags."""
    sound_hold_s: float = knob(SOUND_HOLD_S, above=0.0)
    """A held sound reading expires after this long (robot clock)."""
    head_settle_timeout_s: float = knob(0.3, above=0.0)
    """Longest wait for the head to reach a step's target (1 deg at 0.15 of its speed takes ~20 ms)."""
    motion_timeout_s: float = knob(10.0, above=0.0)
    """Longest wait for a blocking motion (moveTo, goToPosture, wakeUp, say)."""
    call_timeout_s: float = knob(2.0, above=0.0)
    """Longest wait for any other call (reads, setAngles, stopMove, service lookups); a read takes
    milliseconds."""
    connect_timeout_s: float = knob(5.0, above=0.0)
    """Longest wait for the peer to complete qi's handshake (in the child process, then here)."""
    close_step_s: float = knob(0.3, above=0.0)
    """Longest wait to open a session again when ``close`` finds the link lost."""
    close_budget_s: float = knob(1.2, above=0.0)
    """Longest time ``close`` waits for the give-back calls, all sent at once: a run must end
    within 2 s of Ctrl-C."""
    force: bool = False
    """Move even when external collision protection is off."""
    take_over: bool = False
    """Take the robot from another pepper-mj run that holds it (that run ends touching nothing; this one
    gives back the state the first run found)."""

    def __post_init__(self) -> None:
        settings.check(self)
        if not self.greeting.strip():
            raise SettingError("QiRobotConfig.greeting", "must say something: a greeting in silence greets nobody")


class QiRobot(Robot):
    """The Robot protocol over a qi session. Set ``interrupt`` to cut every wait short (the run ends)."""

    def __init__(self, url: str, config: QiRobotConfig | None = None, interrupt: threading.Event | None = None
                 ) -> None:
        self.url = check_url(url)
        self.config = config or QiRobotConfig()
        self.interrupt = interrupt or threading.Event()
        self._secure = self.url.startswith("tcps://")
        self._credentials = credentials(self.interrupt) if self._secure else None
        self.link = QiLink(self.url, self._credentials, self.config, self.interrupt)
        self._restore: dict[str, Any] = {}
        self.hold = claim.Hold(self.link, self.config.motion_timeout_s + 2 * claim.BEAT_S, self.interrupt,
                               self.config.take_over)
        """Its claim on the robot; a beat may stand still for the longest blocking call."""
        self._halt_baseline: list[Any] = []
        self._head = {"HeadYaw": 0.0, "HeadPitch": 0.0}
        self._start_heading = 0.0  # degrees, odometry frame
        self._heading = 0.0
        self._sound = SoundHold()
        self._motion = BodyMotion()
        self._tracked: int | None = None
        self._sound_floor = -math.inf
        self._last_sound_stamp: float | None = None
        self._newest_stamp: float | None = None
        self.give_back_faults: list[str] = []
        """What ``close`` could not give back (a call that failed or did not answer in time)."""

    # -- connection ---------------------------------------------------------------------
    def connect(self) -> None:
        """Check the peer, connect, check the safety state, quiet Autonomous Life and BasicAwareness,
        stand up."""
        check_peer(self.url, self._credentials, self.config.connect_timeout_s, self.interrupt)
        self.link.open(self.config.connect_timeout_s, self.config.call_timeout_s)
        if not self.link.call("ALMotion", "getExternalCollisionProtectionEnabled", "All") and not self.config.force:
            self.link.drop()
            raise RobotError("external collision protection is off on the robot; turn it on, or pass --force")
        try:
            self._restore = self.hold.take(self._state_found, self._restore)
        except RobotError:
            self.link.drop()
            raise
        self.link.call("ALAutonomousLife", "setState", "disabled")
        self._awareness(False)
        for name in keys.EXTRACTORS:
            try:
                self.link.call(name, "subscribe", CLIENT_NAME)
            except RobotError as err:
                if name != VOICE_EXTRACTOR or isinstance(err, Disconnected):
                    raise
                log.warning("no voice cue: %s refused to start (%s); every sound counts as a noise", name, err)
        present = self.link.call("ALMemory", "getDataListName")
        for key in keys.HALT_KEYS:
            if key not in present:
                self.link.call("ALMemory", "insertData", key, 0)
        self._halt_baseline = self.link.call("ALMemory", "getListData", list(keys.HALT_KEYS))
        self.link.call("ALMotion", "wakeUp", timeout_s=self.config.motion_timeout_s)
        self.link.call("ALRobotPosture", "goToPosture", "StandInit", 0.5, timeout_s=self.config.motion_timeout_s)
        self._head = {"HeadYaw": 0.0, "HeadPitch": 0.0}
        self._heading = self._start_heading = self._odometry()
        self._forget_sound()
        log.info("connected to %s; Autonomous Life was %r", self.url, self._restore["life"])

    def _state_found(self) -> dict[str, Any]:
        """What the robot is doing before this run quiets it: what is given back."""
        return {"life": self.link.call("ALAutonomousLife", "getState"), "awareness": self._awareness(None)}

    def _awareness(self, enable: bool | None, timeout_s: float | None = None, interruptible: bool = True) -> Any:
        """Query (None) or set BasicAwareness, with NAOqi 2.9's or 2.5's method names."""
        if enable is None:
            names = ("isEnabled", "isAwarenessRunning")
            args: tuple = ()
        else:
            names = ("setEnabled", "startAwareness" if enable else "stopAwareness")
            args = (enable,)
        try:
            return self.link.call("ALBasicAwareness", names[0], *args, timeout_s=timeout_s,
                                  interruptible=interruptible)
        except (AttributeError, RobotError) as err:
            if isinstance(err, Disconnected):
                raise
            return self.link.call("ALBasicAwareness", names[1], timeout_s=timeout_s, interruptible=interruptible)

    def close(self) -> None:
        """Stop, head to neutral, unsubscribe, give Life and BasicAwareness back; never raises.

        Runs however the run ended, and is not interruptible, but is bounded: every give-back call
        goes out at once (the stop first) and they are waited on together, for ``close_budget_s`` at
        most, so a call that hangs holds back none of the others. What did not answer, or failed, is
        in ``give_back_faults``. A session lost mid-run is opened once more to give the robot back."""
        self.give_back_faults = []
        if not self.hold.claimed or self.hold.taken_by is not None:
            if self.hold.taken_by is not None:
                self.give_back_faults.append(self.hold.given_to())
            self.link.drop()
            return  # nothing on the robot was changed, or it is another run's now
        step_s = self.config.close_step_s
        if self.link.session is None or not self.link.session.isConnected():
            self.link.drop()
            try:
                self.link.open(step_s, step_s, interruptible=False)
            except RobotError as err:
                self._give_back_failed("reaching the robot to give it back", err)
                self.link.drop()
                return
        if self.hold.lost(step_s):
            self.give_back_faults.append(self.hold.given_to())
            self.link.drop()
            return
        steps = [
            ("ALMotion", "stopMove", ()),
            ("ALMotion", "setAngles", (list(keys.HEAD_JOINTS), [0.0, 0.0], 0.1)),
            *[(name, "unsubscribe", (CLIENT_NAME,)) for name in keys.EXTRACTORS],
        ]
        if "awareness" in self._restore:
            enable = bool(self._restore["awareness"])
            steps.append(("ALBasicAwareness", ("setEnabled", "startAwareness" if enable else "stopAwareness"),
                          (enable,)))
        if "life" in self._restore:
            steps.append(("ALAutonomousLife", "setState", (self._restore["life"],)))
        steps.append(self.hold.release_step())
        budget = self.config.close_budget_s
        deadline = time.monotonic() + budget
        calls = [self._send_give_back(service, method, args) for service, method, args in steps]
        sent = [(what, future) for what, future in calls if future is not None]
        while time.monotonic() < deadline and not all(future.isFinished() for _, future in sent):
            time.sleep(POLL_S)
        for what, future in sent:
            if not future.isFinished():
                self._give_back_failed(what, Stalled(f"no answer within {budget:g} s"))
                continue
            try:
                future.value()
            except RuntimeError as err:
                self._give_back_failed(what, err)
        self.link.drop()

    def _send_give_back(self, service: str, method: str | tuple[str, str], args: tuple) -> tuple[str, Any]:
        """Send one give-back call (a method NAOqi 2.9 names and 2.5 does not is sent by its 2.5 name);
        returns what it is and its future (None: it could not be sent)."""
        names = (method,) if isinstance(method, str) else method
        for i, name in enumerate(names):
            what = f"{service}.{name}"
            try:
                return what, self.link.send(service, name, *(args if i == 0 else ()))
            except AttributeError:  # not a method of this NAOqi: the next name
                continue
            except Exception as err:
                self._give_back_failed(what, err)
                return what, None
        self._give_back_failed(f"{service}.{names[0]}", RobotError("no such method on this robot"))
        return names[0], None

    def _give_back_failed(self, what: str, err: BaseException) -> None:
        reason = str(err) if isinstance(err, RobotError) else error_reason(err)
        log.warning("on close, %s: %s", what, reason)
        self.give_back_faults.append(f"{what}: {reason}")

    def reconnect(self) -> None:
        self.link.drop()
        self.connect()

    # -- percepts -----------------------------------------------------------------------
    def _odometry(self) -> float:
        """The body's heading in the odometry frame, degrees (a fault, not a guess, when it is not a number)."""
        position = self.link.call("ALMotion", "getRobotPosition", True)
        try:
            heading = float(position[2])
        except (TypeError, ValueError, IndexError):
            heading = math.nan
        if not math.isfinite(heading):
            raise RobotError(f"ALMotion.getRobotPosition answered {position!r}: no finite heading")
        return pepper.deg(heading)

    def read(self) -> Reading:
        self.hold.beat()
        reply = self.link.call("ALMemory", "getListData", list(READ_KEYS))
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
        self._hold_sound(values[keys.SOUND_LOCATED], stamps[0], bool(speech_detected(values[keys.SPEECH_DETECTED])))
        face, body = face_angles(values[keys.FACE_DETECTED]), nearest_body(values[keys.PEOPLE_DETECTED])
        obs = sensed_state(
            face,
            None if body is None else body[0],
            self._sound.body_bearing_deg(self._heading),
            sonar_m(values[keys.SONAR_FRONT]),
            self._sound.voice,
            self._body_motion(face is not None, body, stamps[2]),
        )
        changed = [(k, values[k]) for k, before in zip(keys.HALT_KEYS, self._halt_baseline, strict=True)
                   if values[k] != before]
        halt = f"{changed[0][0]} changed to {changed[0][1]!r}" if changed else None
        return Reading(obs, self._newest_stamp, [f"malformed {k}" for k in faults], halt, self._tracked)

    def _body_motion(self, face_seen: bool, body: tuple[Any, int | None] | None, stamp: float | None) -> float:
        """The motion cue of the nearest body's Id (while only a face is seen, whom it followed) from its
        PositionInWorldFrame (own deadline); keys gone: not seen to stand; nobody followed reads 0."""
        self._tracked = body[1] if body is not None else self._tracked if face_seen else None
        stamp = stamp if body is not None else self._newest_stamp
        if self._tracked is None or stamp is None:
            return self._motion.update(0.0, None, None)
        try:
            value = self.link.call("ALMemory", "getData", person_position_key(self._tracked))
        except (Disconnected, Interrupted, TakenOver):
            raise
        except RobotError:  # the person left between the two reads: NAOqi removed their keys
            value = None
        floor, who = floor_position(value), self._tracked
        if floor is None:
            self._tracked = None
        return self._motion.update(stamp, who, floor or (math.nan, math.nan))

    def _hold_sound(self, value: Any, stamp: float | None, voice: bool) -> None:
        """A new SoundLocated reading joins the held sound; it is a voice when SpeechDetected says so."""
        if stamp is not None and stamp != self._last_sound_stamp and stamp > self._sound_floor:
            self._last_sound_stamp = stamp
            relative = sound_bearing_deg(value)
            if relative is not None and not own_body_sound(value):  # the robot's own motors: not held
                self._sound.add(stamp, relative + self._heading, voice)
        if self._newest_stamp is not None:
            self._sound.expire(self._newest_stamp, self.config.sound_hold_s)

    def _forget_sound(self) -> None:
        self._sound.clear()
        self._sound_floor = self._newest_stamp if self._newest_stamp is not None else -math.inf

    # -- commands -----------------------------------------------------------------------
    def execute(self, action: Action) -> float | None:
        """Send the action; returns the ``time.perf_counter()`` at which its command went out."""
        if action is Action.WAIT:
            return None
        step_of = joint_step(action)
        if step_of is not None and step_of[0] in keys.HEAD_JOINTS:
            joint, step = step_of
            low, high = HEAD_RANGE_RAD[joint]
            self._head[joint] = min(max(self._head[joint] + step, low), high)
            fraction = min(max(self.config.head_speed_fraction, 0.01), 1.0)
            targets = [self._head[j] for j in keys.HEAD_JOINTS]
            self.link.call("ALMotion", "setAngles", list(keys.HEAD_JOINTS), targets, fraction)
            sent = time.perf_counter()
            self._settle_head(targets)
            return sent
        if step_of is not None:  # the base: BaseYaw stands for the omni base's rotation
            return self.link.motion("ALMotion", "moveTo", 0.0, 0.0, step_of[1])
        if action is Action.RESET:
            sent = self.link.motion("ALRobotPosture", "goToPosture", "StandInit", 0.5)
        else:  # INTERACT, then the head looks ahead again, as at the start of a run
            sent = self.link.motion("ALAnimatedSpeech", "say", self.config.greeting)
            fraction = min(max(self.config.head_speed_fraction, 0.01), 1.0)
            self.link.call("ALMotion", "setAngles", list(keys.HEAD_JOINTS), [0.0, 0.0], fraction)
        # either way the base turns back to its post, the heading the run started with
        back = pepper.rad(pepper.wrap_deg(self._start_heading - self._odometry()))
        if abs(back) > 1e-3:
            self.link.motion("ALMotion", "moveTo", 0.0, 0.0, back)
        self._forget_sound()
        # the posture and the speech animation moved the head: steps go on from where it is now
        self._head = self._head_angles()
        return sent

    def _head_angles(self) -> dict[str, float]:
        """The head's commanded angles as the robot reports them; a reply that is not two finite angles is
        not kept (one bad reading would steer every later step): the posture's, the head ahead, instead."""
        commanded = self.link.call("ALMotion", "getAngles", list(keys.HEAD_JOINTS), False)
        try:
            angles = [float(a) for a in commanded]
        except (TypeError, ValueError):
            angles = []
        if len(angles) != len(keys.HEAD_JOINTS) or not all(math.isfinite(a) for a in angles):
            log.warning("ALMotion.getAngles answered %r: the head taken as ahead, as the posture puts it", commanded)
            return {joint: 0.0 for joint in keys.HEAD_JOINTS}
        return dict(zip(keys.HEAD_JOINTS, angles, strict=True))

    def _settle_head(self, targets: list[float]) -> None:
        """Wait (briefly) until the head reaches its targets, so that the next percept is taken
        after the step, as in the worlds the policy was trained and validated in."""
        deadline = time.monotonic() + self.config.head_settle_timeout_s
        while time.monotonic() < deadline:
            angles = self.link.call("ALMotion", "getAngles", list(keys.HEAD_JOINTS), True)
            if max(abs(a - t) for a, t in zip(angles, targets, strict=True)) < HEAD_SETTLED_RAD:
                return
            time.sleep(0.005)

    def stop(self) -> None:
        self.link.call("ALMotion", "stopMove")
