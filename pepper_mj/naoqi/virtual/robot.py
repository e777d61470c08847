"""The virtual Pepper behind the NAOqi services: one physics thread, its memory, its motion.

One thread ticks the staged :class:`~pepper_mj.worlds.pepper_sim.PepperSim` in
(scaled) real time, applies the base velocity and the wave, writes what is
sensed into ALMemory the way the extractors do (the formats of
:mod:`pepper_mj.naoqi.percepts`), and lets the :class:`Stager` judge the
scene. The services (:mod:`pepper_mj.naoqi.virtual.services`) call the public
methods here, under ``lock``.
"""

from __future__ import annotations

import logging
import math
import threading
import time
from collections import deque
from collections.abc import Callable, Sequence
from typing import Any

from pepper_mj import pepper
from pepper_mj.actions import Action
from pepper_mj.naoqi import keys
from pepper_mj.naoqi.percepts import (
    Pose6D,
    face_detected_value,
    people_detected_value,
    person_position_key,
    person_position_value,
    sonar_value,
    sound_located_value,
    speech_detected_value,
    stamp_value,
)
from pepper_mj.naoqi.virtual.hall_stage import HallStager
from pepper_mj.naoqi.virtual.staging import Stager, VirtualConfig
from pepper_mj.scenes.cases import Case, paper_cases
from pepper_mj.sensors import Capture
from pepper_mj.task import Outcome, Percept
from pepper_mj.worlds.pepper_sim import CONTROL_TICK_S, JOINTS, WAVE, WAVE_S, Sensed

log = logging.getLogger("pepper_mj.virtual")

PERCEPTION_PERIOD_S = 0.1  # face and people extractors: about 10 Hz
LOG_LENGTH = 20_000
"""How many of the latest calls and motions the robot remembers (a minute of a loop at 200 Hz): a server
that runs for days must not grow with them."""
SPEECH_S_PER_CHAR = 0.06
STAND_HEAD_SPEED_FRACTION = 0.3  # goToPosture's head speed


class VirtualPepper:
    """The robot behind the services: a stager of scenes, one physics thread, ALMemory."""

    def __init__(self, cases: Sequence[Case] | None = None, config: VirtualConfig | None = None) -> None:
        self.config = config or VirtualConfig()
        self.lock = threading.RLock()
        self.ticked = threading.Condition(self.lock)
        self.memory: dict[str, Any] = {keys.SAID: [], keys.EPISODES: [], keys.SONAR_FRONT: sonar_value(None)}
        self.signals: dict[str, Callable[[Any], None]] = {}
        # fault injection, for tests of the bridge's safety behaviour
        self.overrides: dict[str, Any] = {}
        self.memory_latency_s = 0.0
        self.failures: dict[str, str] = {}
        """Service calls ("ALMotion.wakeUp") that raise the given message, as a faulty robot's would."""
        self.hangs: set[str] = set()
        """Service calls ("ALMotion.moveTo") that never return while they are in the set and the robot runs."""
        self.tampered: dict[str, Callable[[Any], Any]] = {}
        """Service calls ("ALMemory.getListData") whose reply passes through the function, as a faulty
        robot's would (a short list, a NaN)."""
        self.call_log: deque[tuple[float, str]] = deque(maxlen=LOG_LENGTH)
        """(wall time, "Service.method") of the latest service calls received."""
        self.perception_paused = False
        self.subscribers: dict[str, set[str]] = {name: set() for name in keys.EXTRACTORS}
        self.awake = False
        self.life_state = "solitary"
        self.awareness = True
        self.collision_protection = True
        self.motion_log: deque[tuple[float, str]] = deque(maxlen=LOG_LENGTH)
        """(wall time, call) of the latest accepted motion commands."""
        self._last_command = 0.0
        self._wave_start: float | None = None
        self._base_velocity = 0.0
        self._next_percept = 0.0
        self._readings = 0
        self._percept: Percept  # the percept the waiting judge uses: sensed at most one period ago
        self._seen: int | None = None  # whose face or body it holds
        self._clock = 0.0  # robot time across scenes
        self._epoch = time.time()
        self._running = False
        self._thread: threading.Thread | None = None
        self.calls_waiting = 0
        self.stager: Stager | HallStager
        if self.config.hall is not None:
            self.stager = HallStager(self.config.hall, self.config.seed, self.config.world, self._on_stage)
        else:
            self.stager = Stager(paper_cases() if cases is None else cases, self.config, self._on_stage,
                                 self._on_record)
        self.stager.stage_next(self._clock)

    @property
    def sim(self):
        """The staged scene's simulator."""
        return self.stager.sim

    @property
    def judging(self) -> bool:
        return self.stager.judging

    @property
    def finished(self) -> bool:
        return self.stager.finished

    @property
    def scene_serial(self) -> int:
        return self.stager.serial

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
        sim = self.sim
        if self._base_velocity:
            sim.set_joint_target("BaseYaw", sim.joint_targets()[0] + self._base_velocity * CONTROL_TICK_S)
        if self._wave_start is not None:
            self._wave_step()
        if not sim.tick():
            self.stager.end(Outcome.FAULT, self._clock, note=sim.fault)
            return
        self._clock += CONTROL_TICK_S
        if not self.perception_paused:
            self._publish()
        self.stager.judge_time(self._clock, self._clock - self._last_command, self._percept, self._seen)

    def now(self) -> float:
        """Robot time in seconds since the virtual robot started."""
        return self._clock

    def _timestamp(self, robot_time: float | None = None) -> list[int]:
        return stamp_value(self._epoch + (self._clock if robot_time is None else robot_time))

    def _on_stage(self) -> None:
        """A scene was (re)staged: what belonged to the last one stops; what the robot sees changes
        now, not one perception period later."""
        self._last_command = self._clock
        self._base_velocity = 0.0
        self._wave_start = None
        self._readings = 0
        self._sense()
        self._next_percept = self._clock
        if not self.perception_paused:
            self._publish()

    def _sense(self) -> Sensed:
        sensed = self.sim.sense()
        self._percept, self._seen = sensed.percept(), sensed.person
        return sensed

    def _on_record(self, records: list[dict[str, Any]]) -> None:
        self.memory[keys.EPISODES] = list(records)  # a new list: readers keep the snapshot they got

    # -- perception -----------------------------------------------------------------------
    def _publish(self) -> None:
        sim = self.sim
        if sim.sound_readings != self._readings:
            self._readings = sim.sound_readings
            if self.subscribers["ALSpeechRecognition"]:  # its voice activity, as the reading is heard
                self._write(keys.SPEECH_DETECTED, speech_detected_value(sim.scene.sound_is_voice))
            if self.subscribers["ALSoundLocalization"] and sim.sound_capture is not None:
                self._write(keys.SOUND_LOCATED, self._sound_located(sim.sound_capture))
        if self._clock + 1e-9 < self._next_percept:
            return
        self._next_percept = self._clock + PERCEPTION_PERIOD_S
        sensed = self._sense()  # the percept the waiting judge uses, and the raw values the extractors report
        stamp = self._timestamp()
        camera = self._camera_pose()
        if self.subscribers["ALFaceDetection"]:
            self._write(keys.FACE_DETECTED, face_detected_value(stamp, sensed.face, camera))
        if self.subscribers["ALPeoplePerception"]:
            person_id = 1 if sensed.person is None else self.stager.person_id(sensed.person)
            self._write(keys.PEOPLE_DETECTED, people_detected_value(stamp, sensed.body, camera, person_id))
            if sensed.person is not None:  # tracked, and its keys updated, while its face or body is seen
                self._write(person_position_key(person_id), person_position_value(sim.body_point(sensed.person)))
        self._write(keys.SONAR_FRONT, sonar_value(sensed.sonar_m))

    def _sound_located(self, capture: Capture) -> list:
        base, _, pitch = (pepper.deg(float(q)) for q in self.sim.joint_angles())
        head_yaw = pepper.rad(capture.head_world_yaw_deg - base)
        head = [0.0, 0.0, pepper.HEAD_YAW_AXIS_HEIGHT_M, 0.0, pepper.rad(pitch), head_yaw]
        return sound_located_value(self._timestamp(self.stager.scene_start + capture.time_s), capture.azimuth_deg, head,
                                   capture.elevation_deg, capture.confidence, capture.energy)

    def _camera_pose(self) -> Pose6D:
        _, yaw, pitch = self.sim.joint_angles()
        return [pepper.CAMERA_OFFSET_IN_HEAD_M[0], 0.0, pepper.CAMERA_HEIGHT_M, 0.0, float(pitch), float(yaw)]

    # -- memory -----------------------------------------------------------------------------
    def _write(self, key: str, value: Any) -> None:
        value = self.overrides.get(key, value)
        self.memory[key] = value
        signal = self.signals.get(key)
        if signal is not None:
            signal(value)

    def insert(self, key: str, value: Any) -> None:
        """ALMemory.insertData: store ``value`` and raise the key's event."""
        self._write(key, value)

    def connect_signal(self, key: str, signal: Callable[[Any], None]) -> None:
        """Call ``signal(value)`` on every write of ``key`` (ALMemory.subscriber)."""
        self.signals[key] = signal

    def delay_memory(self) -> None:
        """The injected memory latency, if any (outside the lock: a slow link, not a slow robot)."""
        if self.memory_latency_s:
            time.sleep(self.memory_latency_s)

    def before_call(self, call: str) -> bool:
        """Log a service call and apply a failure injected for it (raise); True: it hangs (injected), and
        is to be answered only once the hang is lifted (:meth:`after_hang`)."""
        self.call_log.append((time.monotonic(), call))
        if call in self.failures:
            raise RuntimeError(self.failures[call])
        if call in self.hangs:
            log.warning("%s hangs (injected)", call)
            return True
        return False

    def after_hang(self, call: str) -> None:
        """Wait, on the caller's own thread, until ``call`` no longer hangs (or the robot stops)."""
        self.wait_until(lambda: call not in self.hangs, math.inf)

    # -- motion -----------------------------------------------------------------------------
    def command(self, name: str) -> bool:
        """Log a motion command; False (ignored) while the robot is not awake, as on Pepper."""
        if not self.awake:
            log.warning("%s ignored: the robot is not awake (call ALMotion.wakeUp)", name)
            return False
        self.touch()
        self.motion_log.append((time.monotonic(), name))
        return True

    def touch(self) -> None:
        """Something happened that waiting must not be judged across (a command, speech)."""
        self._last_command = self._clock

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

    def wait_settled(self, robot_seconds: float) -> bool:
        """Block until the servos settle or the scene changes (at most ``robot_seconds``)."""
        serial = self.scene_serial
        return self.wait_until(lambda: self.scene_serial != serial or self.sim.settled(), robot_seconds)

    def set_base_velocity(self, rad_s: float) -> None:
        """ALMotion.move's rotation, clamped to the base's maximum; 0 stops it."""
        limit = pepper.BASE_ANGULAR_SPEED_MAX_RAD_S
        self._base_velocity = min(max(rad_s, -limit), limit)

    @property
    def base_moving(self) -> bool:
        return bool(self._base_velocity)

    def stop_base(self) -> None:
        """ALMotion.stopMove: no velocity, the base held where it is."""
        self._base_velocity = 0.0
        self.sim.set_joint_target("BaseYaw", float(self.sim.joint_angles()[0]))

    def start_wave(self) -> float:
        self._wave_start = self._clock
        return WAVE_S

    def _wave_step(self) -> None:
        elapsed = self._clock - self._wave_start
        for *targets, seconds in WAVE:
            if elapsed < seconds:
                self.sim.set_arm_targets(tuple(targets))
                return
            elapsed -= seconds
        self.sim.set_arm_targets(tuple(WAVE[-1][:3]))
        self._wave_start = None

    def judge_terminal(self, action: Action, takes_s: float) -> float:
        """INTERACT or RESET, judged on what the robot senses now, effective ``takes_s`` later; returns
        how much longer the call lasts (a hall's conversation after a greeting)."""
        self._sense()
        return self.stager.judge_terminal(action, self._percept, self._seen, self._clock + takes_s) or 0.0

    def say(self, text: str, animated: bool) -> float:
        """ALTextToSpeech/ALAnimatedSpeech.say: record the text (animated speech also waves), judge
        INTERACT; returns the robot seconds the speech takes."""
        self.memory[keys.SAID] = [*self.memory[keys.SAID], str(text)]
        seconds = max(1.0, SPEECH_S_PER_CHAR * len(str(text)))
        if animated and self.command("say"):
            seconds = max(seconds, self.start_wave())
        else:
            self.touch()
        return seconds + self.judge_terminal(Action.INTERACT, takes_s=seconds)

    def stand_up(self) -> None:
        """goToPosture("StandInit"): the head to neutral; the first one after wakeUp starts judging."""
        if not self.judging:
            self.stager.start_judging(self._clock)
        else:
            self.judge_terminal(Action.RESET, takes_s=0.5)
        for joint in JOINTS[1:]:
            self.sim.set_joint_target(joint, 0.0, STAND_HEAD_SPEED_FRACTION * pepper.HEAD_YAW_MAX_SPEED_RAD_S)

    def rest(self) -> None:
        """ALMotion.rest: not awake, and judging stops until the next stand-up."""
        self.awake = False
        self.stager.judging = False

