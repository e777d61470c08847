"""A virtual Pepper: NAOqi's services on a qi standalone session, backed by the MuJoCo world.

The services carry NAOqi's names, methods and data formats (ALMotion,
ALMemory, the perception extractors, speech, posture, Autonomous Life,
BasicAwareness), so a client written for a real Pepper runs against it
unchanged over the real qi protocol. Behind them one physics thread steps the
MuJoCo world in (scaled) real time, turns ALMotion calls into servo targets
(clamped to the joint ranges as the robot clamps them) and writes the
percepts into ALMemory the way the extractors do.

Scenes are staged one after another (the paper's five scenarios in turn, or
the families of a scene file). Each ends when the robot speaks (INTERACT),
stands up again (RESET: ``goToPosture``), has waited ``wait_judge_s`` without
moving where waiting completes the scene, runs out of time or leaves the
task's bounds; the outcome is judged by the shared task module on the
world's own percepts and appended to ``PepperMJ/Episodes``. Judging starts
once a client has woken the robot and stood it up, as every NAOqi program
does; the scene is restaged at that moment. After a scene that did not end
in INTERACT or RESET an empty room follows for ``intermission_s``, so a
sound held by the client from the last scene cannot leak into the next.
"""

from __future__ import annotations

import logging
import math
import threading
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

from pepper_mj import spec
from pepper_mj.actions import Action
from pepper_mj.evaluation import Case, episode_seed, paper_cases
from pepper_mj.naoqi import keys
from pepper_mj.scenarios import Scene
from pepper_mj.task import COMPLETIONS, Outcome, judge, out_of_bounds
from pepper_mj.worlds import make_world
from pepper_mj.worlds.mujoco import CONTROL_TICK_S, MAX_SPEED_RAD_S, WAVE, MujocoEnv

log = logging.getLogger("pepper_mj.virtual")

PERCEPTION_PERIOD_S = 0.1  # face and people extractors: about 10 Hz
SONAR_NOTHING_M = 5.0  # what the sonar key holds when nothing is in range
SPEECH_S_PER_CHAR = 0.06
JOINT_NAMES = MujocoEnv.JOINTS[1:]


@dataclass(frozen=True)
class VirtualConfig:
    """How scenes are staged and judged (robot seconds, i.e. simulated time)."""

    seed: int = 0
    time_factor: float = 1.0
    """Robot seconds per wall second."""
    wait_judge_s: float = 3.0
    """A scene that waiting completes ends after this long without a motion command."""
    scene_timeout_s: float = 90.0
    intermission_s: float = 15.0
    episodes: int = 0
    """Stop staging after this many judged scenes (0 = forever)."""

    def __post_init__(self) -> None:
        for name in ("time_factor", "wait_judge_s", "scene_timeout_s"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0):
                raise ValueError(f"{name} must be a positive finite number, got {value!r}")
        if not (math.isfinite(self.intermission_s) and self.intermission_s >= 0) or self.episodes < 0:
            raise ValueError("intermission_s and episodes must not be negative")


def _names(names: Any) -> list[str]:
    """ALMotion's joint argument: a name, a list of names, or the chain name "Head"."""
    listed = [names] if isinstance(names, str) else list(names)
    out: list[str] = []
    for name in listed:
        if name == "Head":
            out.extend(JOINT_NAMES)
        elif name in JOINT_NAMES:
            out.append(name)
        else:
            raise RuntimeError(f"ALMotion: unknown joint or chain {name!r} (the virtual Pepper has {JOINT_NAMES})")
    return out


def _floats(values: Any, count: int) -> list[float]:
    listed = [values] if isinstance(values, (int, float)) else list(values)
    if len(listed) == 1 and count > 1:
        listed = listed * count
    if len(listed) != count or not all(isinstance(v, (int, float)) and math.isfinite(v) for v in listed):
        raise RuntimeError(f"ALMotion: expected {count} finite angle(s), got {values!r}")
    return [float(v) for v in listed]


class VirtualPepper:
    """The robot behind the services: one MuJoCo world per scene family, one physics thread."""

    def __init__(self, cases: Sequence[Case] | None = None, config: VirtualConfig | None = None) -> None:
        self.config = config or VirtualConfig()
        self.cases = list(cases) if cases is not None else paper_cases()
        self.lock = threading.RLock()
        self.ticked = threading.Condition(self.lock)
        self.memory: dict[str, Any] = {keys.SAID: [], keys.EPISODES: [], keys.SONAR_FRONT: SONAR_NOTHING_M}
        self.signals: dict[str, Any] = {}
        # fault injection, for tests of the bridge's safety behaviour
        self.overrides: dict[str, Any] = {}
        self.memory_latency_s = 0.0
        self.perception_paused = False
        self.subscribers: dict[str, set[str]] = {name: set() for name in keys.EXTRACTORS}
        self.awake = False
        self.judging = False
        self.life_state = "solitary"
        self.awareness = True
        self.collision_protection = True
        self.motion_log: list[tuple[float, str]] = []  # (wall time, call) of every accepted motion command
        self._worlds: dict[Any, MujocoEnv] = {}
        self._case_index = -1
        self._episode_counts = [0] * len(self.cases)
        self._empty_world = self._world(None)
        self.env = self._empty_world
        self._scene_start = 0.0
        self._last_command = 0.0
        self._intermission_until: float | None = None
        self._pending: tuple[Outcome, float] | None = None  # outcome, robot time it takes effect
        self._wave_start: float | None = None
        self._base_velocity = 0.0
        self._next_percept = 0.0
        self._readings = 0
        self._clock = 0.0  # robot time across scenes
        self._epoch = time.time()
        self._running = False
        self._thread: threading.Thread | None = None
        self.calls_waiting = 0
        self._stage_next()

    # -- the physics thread -------------------------------------------------------------
    def start(self) -> VirtualPepper:
        self._running = True
        self._thread = threading.Thread(target=self._run, name="virtual-pepper", daemon=True)
        self._thread.start()
        return self

    def stop(self) -> None:
        """Stop the physics; blocking calls in progress return (a qi session must not close under them)."""
        self._running = False
        if self._thread is not None:
            self._thread.join(timeout=5.0)
        with self.lock:
            self.ticked.notify_all()
        deadline = time.monotonic() + 2.0
        while self.calls_waiting and time.monotonic() < deadline:
            time.sleep(0.01)

    @property
    def finished(self) -> bool:
        n = self.config.episodes
        return n > 0 and len(self.memory[keys.EPISODES]) >= n

    def _run(self) -> None:
        period = CONTROL_TICK_S / self.config.time_factor
        deadline = time.perf_counter()
        while self._running:
            with self.lock:
                self._tick()
                self.ticked.notify_all()
            deadline += period
            delay = deadline - time.perf_counter()
            if delay > 0:
                time.sleep(delay)
            else:
                deadline = time.perf_counter()  # running late: do not try to catch up in a burst

    def _tick(self) -> None:
        env = self.env
        if self._base_velocity:
            env.set_joint_target("BaseYaw", env.joint_targets()[0] + self._base_velocity * CONTROL_TICK_S)
        if self._wave_start is not None:
            self._wave_step()
        if not env.tick():
            self._end(Outcome.FAULT, note=env.fault)
            return
        self._clock += CONTROL_TICK_S
        if not self.perception_paused:
            self._publish()
        self._judge_time()

    def now(self) -> float:
        """Robot time in seconds since the virtual robot started."""
        return self._clock

    def _timestamp(self, robot_time: float | None = None) -> list[int]:
        t = self._epoch + (self._clock if robot_time is None else robot_time)
        return [int(t), int((t - int(t)) * 1e6)]

    # -- scenes -------------------------------------------------------------------------
    def _world(self, case: Case | None) -> MujocoEnv:
        family = None if case is None else case.family
        key = None if family is None else family.name
        if key not in self._worlds:
            self._worlds[key] = make_world("mujoco", family)
        return self._worlds[key]

    def _stage(self, env: MujocoEnv, seed: int, options: dict[str, Any]) -> None:
        self.env = env
        env.reset(seed=seed, options=options)
        self._scene_start = self._clock
        self._last_command = self._clock
        self._base_velocity = 0.0
        self._pending = None
        self._wave_start = None
        self._readings = 0
        self._next_percept = self._clock
        if not self.perception_paused:
            self._publish()  # what the robot sees changes with the scene, not one period later

    def _stage_next(self) -> None:
        if self.finished:
            self._stage(self._empty_world, 0, {"scene": Scene()})
            self._case_index = -2
            return
        self._case_index = (self._case_index + 1) % len(self.cases)
        self._stage_case()

    def _stage_case(self) -> None:
        case = self.cases[self._case_index]
        index = self._episode_counts[self._case_index]
        seed = episode_seed(self.config.seed, case.seed_key, index)
        self._stage(self._world(case), seed, case.options(seed))
        log.info("staged %s (episode %d), expecting %s", case.key, index, self.env.scene.expected.value)

    def _staged_case(self) -> Case | None:
        return self.cases[self._case_index] if self._case_index >= 0 and self._intermission_until is None else None

    def _end(self, outcome: Outcome, note: str | None = None) -> None:
        case = self._staged_case()
        if case is None or not self.judging:
            return
        expected = self.env.scene.expected
        record = {
            "scene": str(case.key),
            "expected": expected.value,
            "outcome": outcome.value,
            "success": outcome in COMPLETIONS and outcome is expected,
            "robot_seconds": round(self._clock - self._scene_start, 3),
        }
        if note:
            record["note"] = note
        self._episode_counts[self._case_index] += 1
        self.memory[keys.EPISODES] = [*self.memory[keys.EPISODES], record]
        log.info("scene %s: %s (expected %s)", case.key, outcome.value, expected.value)
        if outcome in (Outcome.INTERACTED, Outcome.WRONG_INTERACT, Outcome.RETURNED, Outcome.WRONG_RESET):
            self._stage_next()
        else:
            self._stage(self._empty_world, 0, {"scene": Scene()})
            self._intermission_until = self._clock + self.config.intermission_s

    def _judge_time(self) -> None:
        if self._pending is not None and self._clock >= self._pending[1]:
            outcome, _ = self._pending
            self._pending = None
            self._end(outcome)
            return
        if self._intermission_until is not None:
            if self._clock >= self._intermission_until:
                self._intermission_until = None
                self._stage_next()
            return
        if not self.judging or self._pending is not None or self._staged_case() is None:
            return
        env = self.env
        if out_of_bounds(env.commanded_pose(), env.config.task):
            self._end(Outcome.BOUNDARY)
            return
        scene_time = self._clock - self._scene_start
        idle = self._clock - self._last_command
        waiting = None
        if idle >= self.config.wait_judge_s or scene_time >= self.config.scene_timeout_s:
            percept = env.percept  # sensed at most one perception period ago
            waiting = judge(percept, Action.WAIT, percept, env.config.task)
        if waiting is not None and waiting.terminated and waiting.outcome in COMPLETIONS:
            self._end(waiting.outcome)
        elif scene_time >= self.config.scene_timeout_s:
            done = waiting is not None and waiting.outcome in COMPLETIONS
            self._end(waiting.outcome if done else Outcome.TIMEOUT)

    def _judge_terminal(self, action: Action, takes_s: float) -> None:
        """INTERACT or RESET: judged on the percept at the moment of the call, effective after it."""
        if not self.judging or self._pending is not None or self._staged_case() is None:
            return
        percept = self.env.perceive()
        result = judge(percept, action, percept, self.env.config.task)
        self._pending = (result.outcome, self._clock + takes_s)

    # -- perception -----------------------------------------------------------------------
    def _publish(self) -> None:
        env = self.env
        localizer = env.localizer
        if localizer.readings != self._readings:
            self._readings = localizer.readings
            if self.subscribers["ALSoundLocalization"] and localizer.capture is not None:
                self._write(keys.SOUND_LOCATED, self._sound_located(*localizer.capture))
        if self._clock + 1e-9 < self._next_percept:
            return
        self._next_percept = self._clock + PERCEPTION_PERIOD_S
        env.perceive()  # the percept the waiting judge uses, and the raw values the extractors report
        face, body, sonar = env.sensed
        stamp = self._timestamp()
        camera = self._camera_poses()
        if self.subscribers["ALFaceDetection"]:
            if face is None:
                self._write(keys.FACE_DETECTED, [])
            else:
                shape = [0, spec.rad(face[0]), spec.rad(face[1]), 0.12, 0.12]
                faces = [[shape, [0, [], [], [], []]], [4, []]]
                self._write(keys.FACE_DETECTED, [stamp, faces, *camera, 0])
        if self.subscribers["ALPeoplePerception"]:
            people = [] if body is None else [[1, 1.5, spec.rad(body[1]), spec.rad(body[0])]]
            self._write(keys.PEOPLE_DETECTED, [stamp, people, *camera, 0])
        self._write(keys.SONAR_FRONT, SONAR_NOTHING_M if sonar is None else round(sonar, 2))

    def _sound_located(self, capture_s: float, azimuth_deg: float, head_world_yaw_deg: float) -> list:
        base, _, pitch = (spec.deg(float(q)) for q in self.env.joint_angles())
        head_yaw = spec.rad(head_world_yaw_deg - base)
        head = [0.0, 0.0, 0.99, 0.0, spec.rad(pitch), head_yaw]
        stamp = self._timestamp(self._scene_start + capture_s)
        return [stamp, [spec.rad(azimuth_deg), 0.0, 0.7, 0.5], head, head]

    def _camera_poses(self) -> list[list[float]]:
        _, yaw, pitch = self.env.joint_angles()
        pose = [0.09, 0.0, 1.15, 0.0, float(pitch), float(yaw)]
        return [pose, pose]

    def _write(self, key: str, value: Any) -> None:
        value = self.overrides.get(key, value)
        self.memory[key] = value
        signal = self.signals.get(key)
        if signal is not None:
            signal(value)

    # -- motion -----------------------------------------------------------------------------
    def command(self, name: str) -> bool:
        """Log a motion command; False (ignored) while the robot is not awake, as on Pepper."""
        if not self.awake:
            log.warning("%s ignored: the robot is not awake (call ALMotion.wakeUp)", name)
            return False
        self._last_command = self._clock
        self.motion_log.append((time.monotonic(), name))
        return True

    def wait_until(self, done: Callable[[], bool], robot_seconds: float) -> bool:
        """Block a service call until ``done()`` holds or ``robot_seconds`` of robot time pass."""
        with self.lock:
            self.calls_waiting += 1
            try:
                deadline = self._clock + robot_seconds
                wall = time.monotonic() + robot_seconds / self.config.time_factor + 2.0
                while not done() and self._clock < deadline and time.monotonic() < wall and self._running:
                    self.ticked.wait(timeout=0.1)
                return done()
            finally:
                self.calls_waiting -= 1

    def start_wave(self) -> float:
        self._wave_start = self._clock
        return sum(w[-1] for w in WAVE)

    def _wave_step(self) -> None:
        elapsed = self._clock - self._wave_start
        for *targets, seconds in WAVE:
            if elapsed < seconds:
                self.env.set_arm_targets(tuple(targets))
                return
            elapsed -= seconds
        self.env.set_arm_targets(tuple(WAVE[-1][:3]))
        self._wave_start = None

    def stand_up(self) -> None:
        """goToPosture("StandInit"): the head to neutral; the first one after wakeUp starts judging."""
        if not self.judging:
            self.judging = True
            if self._case_index >= 0 and self._intermission_until is None:
                self._stage_case()  # restage: the run starts now
        else:
            self._judge_terminal(Action.RESET, takes_s=0.5)
        for joint in JOINT_NAMES:
            self.env.set_joint_target(joint, 0.0, 0.3 * spec.HEAD_YAW_MAX_SPEED_RAD_S)


# -- the services, NAOqi's API ------------------------------------------------------------------
class ALMotion:
    def __init__(self, robot: VirtualPepper) -> None:
        self._r = robot

    def wakeUp(self) -> None:
        with self._r.lock:
            self._r.awake = True

    def rest(self) -> None:
        with self._r.lock:
            self._r.awake = False
            self._r.judging = False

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
                self._r.env.set_joint_target(joint, target, fraction * MAX_SPEED_RAD_S[joint])

    def angleInterpolationWithSpeed(self, names: Any, targetAngles: Any, maxSpeedFraction: float) -> None:
        self.setAngles(names, targetAngles, maxSpeedFraction)
        self._r.wait_until(self._r.env.settled, 5.0)

    def getAngles(self, names: Any, useSensors: bool) -> list[float]:
        joints = _names(names)
        with self._r.lock:
            env = self._r.env
            values = env.joint_angles() if useSensors else env.joint_targets()
            return [float(values[MujocoEnv.JOINTS.index(j)]) for j in joints]

    def getLimits(self, name: str) -> list[list[float]]:
        limits = {
            "HeadYaw": [-spec.HEAD_YAW_LIMIT_RAD, spec.HEAD_YAW_LIMIT_RAD, spec.HEAD_YAW_MAX_SPEED_RAD_S, 5.428],
            "HeadPitch": [spec.HEAD_PITCH_MIN_RAD, spec.HEAD_PITCH_MAX_RAD, spec.HEAD_PITCH_MAX_SPEED_RAD_S, 5.428],
        }
        return [limits[j] for j in _names(name)]

    def moveTo(self, x: float, y: float, theta: float) -> bool:
        """Blocking, as NAOqi's: turn the base by ``theta`` (the virtual base does not translate)."""
        values = _floats([x, y, theta], 3)
        with self._r.lock:
            if not self._r.command("moveTo"):
                return False
            if abs(values[0]) > 1e-6 or abs(values[1]) > 1e-6:
                log.warning("moveTo: the virtual base only rotates; x=%.3f y=%.3f ignored", values[0], values[1])
            env = self._r.env
            env.set_joint_target("BaseYaw", env.joint_targets()[0] + values[2], spec.BASE_ANGULAR_SPEED_DEFAULT_RAD_S)
            env_now = env
        return self._r.wait_until(lambda: self._r.env is not env_now or env_now.settled(), 10.0)

    def move(self, x: float, y: float, theta: float) -> None:
        values = _floats([x, y, theta], 3)
        with self._r.lock:
            if self._r.command("move"):
                limit = spec.BASE_ANGULAR_SPEED_MAX_RAD_S
                self._r._base_velocity = min(max(values[2], -limit), limit)

    def stopMove(self) -> None:
        with self._r.lock:
            self._r._base_velocity = 0.0
            env = self._r.env
            env.set_joint_target("BaseYaw", float(env.joint_angles()[0]))

    def moveIsActive(self) -> bool:
        with self._r.lock:
            return bool(self._r._base_velocity) or not self._r.env.settled()

    def getRobotPosition(self, useSensors: bool) -> list[float]:
        with self._r.lock:
            env = self._r.env
            base = (env.joint_angles() if useSensors else env.joint_targets())[0]
            return [0.0, 0.0, float(base)]

    def getExternalCollisionProtectionEnabled(self, name: str) -> bool:
        return self._r.collision_protection

    def setExternalCollisionProtectionEnabled(self, name: str, enable: bool) -> None:
        self._r.collision_protection = bool(enable)


class _MemorySubscriber:
    def __init__(self, signal: Any) -> None:
        self.signal = signal


class ALMemory:
    def __init__(self, robot: VirtualPepper) -> None:
        self._r = robot
        self._subscribers: dict[str, _MemorySubscriber] = {}

    def _delay(self) -> None:
        if self._r.memory_latency_s:
            time.sleep(self._r.memory_latency_s)

    def getData(self, key: str) -> Any:
        self._delay()
        with self._r.lock:
            if key not in self._r.memory:
                raise RuntimeError(f"ALMemory.getData: no data for key {key!r}")
            return self._r.memory[key]

    def getListData(self, keyList: list[str]) -> list[Any]:
        self._delay()
        with self._r.lock:
            return [self._r.memory.get(k) for k in keyList]

    def insertData(self, key: str, value: Any) -> None:
        with self._r.lock:
            self._r._write(key, value)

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
                self._r.signals[eventName] = signal
                self._subscribers[eventName] = _MemorySubscriber(signal)
            return self._subscribers[eventName]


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


class _Speech:
    """ALTextToSpeech and ALAnimatedSpeech: ``say`` is recorded; animated speech also waves."""

    def __init__(self, robot: VirtualPepper, animated: bool) -> None:
        self._r = robot
        self._animated = animated

    def say(self, text: str, *configuration: Any) -> None:
        with self._r.lock:
            self._r.memory[keys.SAID] = [*self._r.memory[keys.SAID], str(text)]
            seconds = max(1.0, SPEECH_S_PER_CHAR * len(str(text)))
            if self._animated and self._r.command("say"):
                seconds = max(seconds, self._r.start_wave())
            else:
                self._r._last_command = self._r.now()
            self._r._judge_terminal(Action.INTERACT, takes_s=seconds)
            end = self._r.now() + seconds
        self._r.wait_until(lambda: self._r.now() >= end, seconds + 1.0)


class ALRobotPosture:
    def __init__(self, robot: VirtualPepper) -> None:
        self._r = robot

    def goToPosture(self, postureName: str, maxSpeedFraction: float) -> bool:
        if postureName not in keys.STAND_POSTURES:
            raise RuntimeError(f"ALRobotPosture: the virtual Pepper knows {keys.STAND_POSTURES}, not {postureName!r}")
        with self._r.lock:
            if not self._r.command("goToPosture"):
                return False
            self._r.stand_up()
            env = self._r.env
        return self._r.wait_until(lambda: self._r.env is not env or env.settled(), 5.0)

    def getPosture(self) -> str:
        return "StandInit" if self._r.awake else "Crouch"


class ALAutonomousLife:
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


class ALBasicAwareness:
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

    session = qi.Session()
    try:
        session.listenStandalone(listen_url)
    except RuntimeError as err:
        reason = str(err).strip().splitlines()[-1].split(" [")[0]  # drop libqi's source location
        raise ValueError(f"cannot listen on {listen_url}: {reason}") from None
    for name, service in services(robot).items():
        session.registerService(name, service)
    return session


def episode_summary(records: Sequence[dict[str, Any]]) -> dict[str, dict[str, float]]:
    """Success per scene over the judged episodes."""
    out: dict[str, dict[str, float]] = {}
    for rec in records:
        row = out.setdefault(rec["scene"], {"episodes": 0, "successes": 0})
        row["episodes"] += 1
        row["successes"] += int(rec["success"])
    for row in out.values():
        row["success_rate"] = row["successes"] / row["episodes"]
    return out
