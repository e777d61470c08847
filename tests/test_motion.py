"""The motion cue: a held person's ground speed over the last half second, the same in every world and
over qi from the virtual Pepper's people perception.

Speeds here are hand-computed from straight walks (distance over time), not
read back from the code under test.
"""

from __future__ import annotations

import math
import time
from dataclasses import replace

import numpy as np
import pytest

from pepper_mj.actions import Action
from pepper_mj.checks import SettingError
from pepper_mj.observation import (
    MOTION_FIELDS,
    MOTION_FULL_MPS,
    STILL_M,
    BodyMotion,
    Observation,
    cue_options,
    observation_space,
    state_of_size,
)
from pepper_mj.rewards import judge
from pepper_mj.scenes.crowds import PASSER_CLOSEST_M, PASSER_TO_M, sample_passer
from pepper_mj.scenes.people import Person
from pepper_mj.scenes.scene import Scene
from pepper_mj.scenes.walking import bearing_point
from pepper_mj.task import Outcome, Percept, Pose, TaskConfig

MOTION_TASK = TaskConfig(rewards="who-to-greet", voice_cue=True, motion_cue=True)


def walk_reports(motion: BodyMotion, speed: float, seconds: float, every: float = 0.2, start=(0.0, 0.0), t0=0.0):
    """Report someone walking along x at ``speed`` every ``every`` s; returns the last cue and time."""
    m, t = 0.0, t0
    for k in range(round(seconds / every) + 1):
        t = t0 + k * every
        m = motion.update(t, "a", (start[0] + speed * (t - t0), start[1]))
    return m, t


def test_a_person_seen_once_reads_walking_and_one_who_stands_reads_still() -> None:
    motion = BodyMotion()
    assert motion.update(0.0, 7, (1.0, 0.5)) == 1.0  # nobody has seen them stand yet
    assert motion.update(0.2, 7, (1.0, 0.5)) == 0.0
    assert motion.update(0.4, None, None) == 0.0  # nobody held


def test_a_steady_walk_reads_its_speed_over_the_full_speed() -> None:
    motion = BodyMotion()
    m, _ = walk_reports(motion, 1.2, 3.0)
    assert m == pytest.approx(1.2 / 1.5)
    motion.clear()
    m, _ = walk_reports(motion, 2.4, 3.0)
    assert m == 1.0  # clipped


def test_someone_who_stops_reads_still_soon_after() -> None:
    """Walking at 1.5 m/s for 2 s, reported every 0.2 s, then standing. The window reaches back to
    the newest report at least 0.5 s old: 0.2 s after the stop that is 0.4 s before it (0.6 m over
    0.6 s, m = 1.0 / 1.5), 0.4 s after it 0.2 s before (0.3 m over 0.6 s, m = 0.5 / 1.5), and from
    0.6 s after the stop the stop itself: 0."""
    motion = BodyMotion()
    _, t = walk_reports(motion, 1.5, 2.0)
    stop = (1.5 * 2.0, 0.0)
    m = [motion.update(t + dt, "a", stop) for dt in (0.2, 0.4, 0.6, 0.8, 1.0)]
    assert m[0] == pytest.approx(1.0 / MOTION_FULL_MPS)
    assert m[1] == pytest.approx(0.5 / MOTION_FULL_MPS)
    assert m[2:] == [0.0, 0.0, 0.0]


def test_another_person_or_a_jump_starts_afresh() -> None:
    motion = BodyMotion()
    walk_reports(motion, 0.0, 2.0)
    assert motion.update(2.2, "b", (0.0, 0.0)) == 1.0  # someone else
    motion.clear()
    walk_reports(motion, 0.0, 2.0)
    assert motion.update(2.2, "a", (3.0, 0.0)) == 1.0  # 15 m/s: a swapped label, not a walk
    assert motion.update(2.4, "a", (3.0, 0.0)) == 0.0


def test_a_stander_lost_for_a_moment_still_reads_still_and_one_lost_longer_anew() -> None:
    """Standing, reported every 0.2 s; then one report with nobody held (the edge of the view): back
    0.4 s after their last report, within the 0.5 s window, they still read still; lost for 0.6 s,
    beyond it, they read as someone just come into view. Someone else is never taken for them."""
    motion = BodyMotion()
    for t in (0.0, 0.2, 0.4):
        motion.update(t, "a", (1.0, 0.5))
    assert motion.update(0.6, None, None) == 0.0
    assert motion.update(0.8, "a", (1.0, 0.5)) == 0.0
    assert motion.update(1.0, None, None) == motion.update(1.2, None, None) == 0.0
    assert motion.update(1.4, "a", (1.0, 0.5)) == 1.0
    assert motion.update(1.6, None, None) == 0.0
    assert motion.update(1.8, "b", (1.0, 0.5)) == 1.0


def test_the_same_moment_reported_again_keeps_its_first_position() -> None:
    """Over qi the moment is PeopleDetected's stamp and the position is read after it: a stamp seen
    again with a position read later is not a position at that moment (taken as one, a walk at
    1.2 m/s reported every 0.1 s, its stamp 0.5 s seen again with the position read 0.06 s later,
    would read 0.672 m in 0.5 s, 1.34 m/s)."""
    motion = BodyMotion()
    for k in range(6):
        motion.update(0.1 * k, "a", (0.12 * k, 0.0))
    assert motion.update(0.5, "a", (0.672, 0.0)) == pytest.approx(1.2 / MOTION_FULL_MPS)
    assert motion.update(0.6, "a", (0.72, 0.0)) == pytest.approx(1.2 / MOTION_FULL_MPS)


def test_the_eighth_value_and_its_options() -> None:
    assert state_of_size(8) == MOTION_FIELDS and cue_options(MOTION_FIELDS) == {"voice_cue": True, "motion_cue": True}
    obs = Observation(0.1, 0.0, 0.1, 0.2, -2.0, 0.3, 0.0, 0.6)
    array = obs.to_array(MOTION_FIELDS)
    assert array.shape == (8,) and observation_space(MOTION_FIELDS).contains(array)
    assert Observation.from_array(array).m == pytest.approx(0.6)
    with pytest.raises(SettingError, match="voice_cue"):
        TaskConfig(motion_cue=True)


def centred_close(m: float) -> Percept:
    return Percept(Observation(0.0, 0.0, 0.0, 0.1, -2.0, 0.3, 0.0, m), Pose())


@pytest.mark.parametrize("m, outcome", [(0.0, Outcome.INTERACTED), (STILL_M, Outcome.INTERACTED),
                                        (0.3, Outcome.WRONG_INTERACT), (1.0, Outcome.WRONG_INTERACT)])
def test_with_the_motion_cue_interact_greets_only_someone_who_stands(m, outcome) -> None:
    p = centred_close(m)
    assert judge(p, Action.INTERACT, p, MOTION_TASK).outcome is outcome
    paper = TaskConfig(voice_cue=True)  # without the cue the paper's rule holds whatever m says
    assert judge(p, Action.INTERACT, p, paper).outcome is Outcome.INTERACTED


def test_waiting_while_someone_else_walks_by_pays_as_waiting() -> None:
    task = replace(MOTION_TASK, wait_ends_episode=False)
    walking, standing = centred_close(0.6), centred_close(0.0)
    result = judge(walking, Action.WAIT, walking, task, at_target=False)
    assert (result.reward, result.terminated, result.outcome) == (task.waiting_reward, False, Outcome.NONE)
    assert judge(standing, Action.WAIT, standing, task, at_target=False).reward == task.step_penalty


def test_passers_by_pass_close_and_walk_out_of_reach() -> None:
    rng = np.random.default_rng(5)
    for _ in range(200):
        scene = sample_passer(rng)
        passer = scene.people[0]
        start = bearing_point(passer.azimuth_deg, passer.distance_m)
        end = bearing_point(*passer.waypoints[0])
        way = (end - start) / np.linalg.norm(end - start)
        closest = abs(start[0] * way[1] - start[1] * way[0])  # the line's distance from the robot's axis
        assert PASSER_CLOSEST_M[0] - 1e-9 <= closest <= PASSER_CLOSEST_M[1] + 1e-9
        assert np.linalg.norm(end) >= PASSER_TO_M and scene.keep_waiting
        if scene.target is None:
            assert scene.expected is Outcome.IDLE and len(scene.people) == 1
        else:
            assert scene.target == 1 and scene.expected is Outcome.INTERACTED and not scene.people[1].waypoints


def crossing(speed: float) -> Scene:
    """Someone crossing 1.6 m in front, left to right, at ``speed`` (in view from the start)."""
    start, end = (1.6, 0.8), (1.6, -4.0)
    person = Person(azimuth_deg=math.degrees(math.atan2(start[1], start[0])), distance_m=math.hypot(*start),
                    waypoints=((math.degrees(math.atan2(end[1], end[0])), math.hypot(*end)),), speed_mps=speed,
                    facing_deg=180.0)
    return Scene(people=(person,), keep_waiting=True)


@pytest.mark.parametrize("world", ["panorama", "mujoco"])
def test_both_worlds_read_a_crossing_walkers_speed(world) -> None:
    """The held person walks 0.9 m/s straight: once followed for a second, m = 0.9 / 1.5 in the
    panorama (its dots walk exactly) and in MuJoCo (its mocap bodies do)."""
    from pepper_mj.worlds.mujoco import MujocoEnv
    from pepper_mj.worlds.panorama import PanoramaEnv

    env = (PanoramaEnv if world == "panorama" else MujocoEnv)(voice_cue=True, motion_cue=True)
    obs, _ = env.reset(seed=0, options={"scene": crossing(0.9)})
    cues = [float(obs[7])]
    for _ in range(8):
        obs, *_ = env.step(Action.WAIT)
        if obs[2] != -1.0:  # the body is held
            cues.append(float(obs[7]))
    assert cues[0] == 1.0
    assert cues[-1] == pytest.approx(0.9 / 1.5, abs=0.02)
    env.close()


class _OneScene:
    def __init__(self, scene) -> None:
        self.scene = scene

    def sample(self, rng):
        return self.scene


@pytest.mark.parametrize("speed", [0.0, 0.6])
def test_a_walkers_speed_reaches_the_bridge_from_people_perception(speed):
    """The virtual Pepper writes the held person's PositionInWorldFrame as ALPeoplePerception does; the
    bridge follows that person by PeopleDetected's Id (and tells the loop whom it sees by it) and reads
    the motion cue the worlds compute:
    someone crossing at 0.6 m/s reads 0.6 / 1.5 once followed for a second, someone standing 0."""
    pytest.importorskip("qi")
    from qi_peers import virtual_pepper, wait_for

    from pepper_mj.naoqi.qi_robot import QiRobot
    from pepper_mj.scenes.cases import Case

    with virtual_pepper([Case("crossing", 0, _OneScene(crossing(speed)))], time_factor=1.0) as (robot, url):
        client = QiRobot(url)
        with client:
            cues: list[tuple[float, float]] = []
            labels: set[object] = set()

            def followed_a_second() -> bool:
                reading = client.read()
                if reading.obs.body_seen:
                    cues.append((reading.stamp, reading.obs.m))
                    labels.add(reading.person)
                time.sleep(0.05)
                return len(cues) > 1 and cues[-1][0] - cues[0][0] >= 1.3

            assert wait_for(followed_a_second, 30.0)
        assert cues[0][1] == 1.0, "just seen: nobody has seen them stand"
        assert len(labels) == 1 and isinstance(labels.pop(), int), "the loop is told whom it sees by their Id"
        assert cues[-1][1] == pytest.approx(speed / 1.5, abs=0.05)


def test_the_virtual_pepper_gives_every_staging_its_own_person_ids() -> None:
    """NAOqi gives everyone it starts tracking a new Id; the loop's nobody-twice-in-a-row rule relies on
    it, so a scene's first person is not the last scene's first person to the bridge."""
    from pepper_mj.naoqi.virtual.staging import Stager, VirtualConfig
    from pepper_mj.scenes.cases import paper_cases

    stager = Stager(paper_cases([1]), VirtualConfig(), lambda: None, lambda records: None)
    stager.stage_next(0.0)
    first = (stager.person_id(0), stager.person_id(1))
    stager.stage_next(1.0)
    assert first[0] != first[1] and not {stager.person_id(0), stager.person_id(1)} & set(first)
