"""Halls that replay a recording: where a recorded point lands on the floor, the rule that tells who
wanted the robot (hand-made tracks whose every stop is known), the greeting of a recorded person,
JuPedSim's walkers going round them, one-line errors, and the shipped recorded halls."""

from __future__ import annotations

import json
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("jupedsim")

from pepper_mj.hall import recorded  # noqa: E402
from pepper_mj.hall.crowd import Crowd  # noqa: E402
from pepper_mj.hall.figures import summary  # noqa: E402
from pepper_mj.hall.hall_files import HallFileError  # noqa: E402
from pepper_mj.hall.halls import load_hall  # noqa: E402
from pepper_mj.hall.recordings import read_recording  # noqa: E402
from pepper_mj.hall.replay import Replay  # noqa: E402
from pepper_mj.hall.visitors import State  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
SHARED = ROOT.parent / "shared" / "datasets" / "pedestrians"
FPS = 10.0
Track = list[tuple[float, float]]


def _walk(start: tuple[float, float], end: tuple[float, float], speed: float) -> Track:
    """Points every frame from ``start`` to ``end`` at ``speed`` (``start`` included, ``end`` not)."""
    n = max(1, round(math.dist(start, end) / speed * FPS))
    return [(start[0] + (end[0] - start[0]) * i / n, start[1] + (end[1] - start[1]) * i / n) for i in range(n)]


def _stand(at: tuple[float, float], seconds: float) -> Track:
    return [at] * round(seconds * FPS)


def _trajnet(file: Path, tracks: dict[int, tuple[float, Track]]) -> Path:
    """A trajnet file (``frame id x y``) of tracks starting at their given second."""
    lines = [(round(t0 * FPS) + i, person, x, y) for person, (t0, points) in tracks.items()
             for i, (x, y) in enumerate(points)]
    file.write_text("".join(f"{f} {p} {x:.4f} {y:.4f}\n" for f, p, x, y in sorted(lines)))
    return file


# Pepper at [7, 0.6] facing +y: straight ahead is up the floor.
STOPPER = [*_walk((7, 5), (7, 1.6), 1.0), *_stand((7, 1.6), 6.0), *_walk((7, 1.6), (11.5, 1.6), 1.0)]
"""Walks up to Pepper facing it, stands 6 s 1 m in front, walks on east: wants the robot."""
PASSER = _walk((1.5, 1.8), (11.5, 1.8), 1.3)
"""Crosses 1.2 m in front, never stopping: a passer-by."""
SIDEWAYS = [*_walk((2, 1.5), (6.8, 1.5), 1.0), *_stand((6.8, 1.5), 6.0), *_walk((6.8, 1.5), (11.5, 1.5), 1.0)]
"""Stands 6 s in front, in range, turned sideways: does not face the robot."""
FAR = [*_walk((7, 5.5), (7, 3.6), 1.0), *_stand((7, 3.6), 6.0), *_walk((7, 3.6), (11.5, 3.6), 1.0)]
"""Stands 6 s facing the robot, 3 m away: beyond its interaction range."""
BRIEF = [*_walk((7, 5), (7, 1.6), 1.0), *_stand((7, 1.6), 1.0), *_walk((7, 1.6), (11.5, 1.6), 1.0)]
"""Stops facing it in range for 1 s only: a pause, not a stop."""
TRACKS = {1: (0.0, STOPPER), 2: (16.0, PASSER), 3: (30.0, SIDEWAYS), 4: (46.0, FAR), 5: (60.0, BRIEF)}

HALL = """name = "test square"
floor = [[0, 0], [12, 0], [12, 6], [0, 6], [0, 0]]

[pepper]
at = [7, 0.6]
facing_deg = 90

[recording]
file = "people.txt"
format = "trajnet"
frames_per_s = 10
{extra}
[[entrance]]
name = "west"
from = [0, 1]
to = [0, 5]
rate_per_hour = {rate}

[[exit]]
name = "west"
from = [0, 1]
to = [0, 5]

[[exit]]
name = "east"
from = [12, 1]
to = [12, 5]

[traffic]
passer_by = 1.0
"""


def _hall_file(tmp_path: Path, tracks=TRACKS, rate: int = 0, extra: str = "", text: str = HALL) -> Path:
    _trajnet(tmp_path / "people.txt", tracks)
    file = tmp_path / "hall.toml"
    file.write_text(text.format(extra=extra, rate=rate))
    return file


def _crowd(file: Path, start_s: float = 0.0) -> Crowd:
    return Crowd(load_hall(file), np.random.default_rng(1), np.random.default_rng(2), start_s)


def _by_track(crowd: Crowd) -> dict[int, object]:
    return {v.track: v for v in [*crowd.visitors.values(), *crowd.gone] if v.track is not None}


# -- where the recording lies ---------------------------------------------------------------------------
def test_a_recorded_point_lands_at_origin_plus_the_point_turned_and_moves_between_frames(tmp_path: Path) -> None:
    file = _trajnet(tmp_path / "one.txt", {1: (0.0, _walk((0, 0), (2, 0), 1.0))})  # along +x at 1 m/s
    replay = Replay.place(read_recording(file, "trajnet", FPS), origin=(2.0, 1.0), rotation_deg=90.0, loop=False)
    one = replay.at(0.55)  # between the frames at 0.5 s and 0.6 s
    # p = (0.55, 0) turned by 90 degrees is (0, 0.55): on the floor at (2, 1.55), walking +y
    assert len(one) == 1 and (one.x[0], one.y[0]) == pytest.approx((2.0, 1.55), abs=1e-9)
    assert one.heading[0] == pytest.approx(math.pi / 2) and one.speed_mps[0] == pytest.approx(1.0)
    assert len(replay.at(1.95)) == 0 and len(replay.at(-0.1)) == 0  # the track's last frame is at 1.9 s


def test_a_looped_recording_starts_again_and_an_unlooped_one_empties(tmp_path: Path) -> None:
    file = _trajnet(tmp_path / "one.txt", {1: (0.0, _walk((0, 0), (2, 0), 1.0))})
    looped = Replay.place(read_recording(file, "trajnet", FPS), (0.0, 0.0), 0.0, loop=True)
    once = Replay.place(read_recording(file, "trajnet", FPS), (0.0, 0.0), 0.0, loop=False)
    assert looped.period_s == pytest.approx(2.0)  # the last frame, 1.9 s, and one frame more
    assert looped.time_in_recording(5.3) == pytest.approx(1.3) and once.time_in_recording(5.3) is None
    assert once.time_in_recording(1.3) == pytest.approx(1.3)


# -- who wanted the robot -------------------------------------------------------------------------------
def test_the_rule_says_who_wanted_the_robot_and_for_how_long(tmp_path: Path) -> None:
    crowd = _crowd(_hall_file(tmp_path))
    states: dict[int, set[str]] = {}
    while crowd.time_s < 80.0:
        crowd.tick(0.05, 0.0)
        for visitor in crowd.visitors.values():
            states.setdefault(visitor.track, set()).add(visitor.state)
    people = _by_track(crowd)
    assert set(people) == set(TRACKS) and all(p.left_s is not None for p in people.values())
    stopper = people[1]
    # at 3.4 s they reach the spot (3.4 m at 1 m/s); the velocity by central differences is 0.5 m/s there
    # and 0 from the next frame, 3.5 s, their stop's first: the first tick after it
    assert State.WAITING in states[1] and stopper.wanted_s == pytest.approx(3.5, abs=0.06)
    for track in (2, 3, 4, 5):
        assert people[track].wanted_s is None and states[track] == {State.WALKING}, track
    # y = 1.8 past Pepper at y = 0.6, seen every tick: within 1.3 m/s x 0.025 s of abeam, sqrt(1.2² + 0.03²)
    assert people[2].closest_m == pytest.approx(1.2, abs=5e-4)
    assert people[4].closest_m == pytest.approx(3.0, abs=1e-6)
    # nobody greeted: the stopper stood 6 s unanswered, the whole of it the robot's to answer
    # (their stop's last frame, 9.3 s, the velocity's last below 0.2 m/s)
    assert stopper.response_s == pytest.approx(9.3 - 3.5, abs=0.11) and not stopper.greeted_s


def test_one_who_wanted_the_robot_answers_stays_to_talk_and_leaves_and_a_passer_by_walks_on(tmp_path: Path) -> None:
    crowd = _crowd(_hall_file(tmp_path))
    while not crowd.wanting():
        crowd.tick(0.05, 0.0)
    stopper = crowd.wanting()[0]
    assert stopper.track == 1 and crowd.greet(stopper.id, crowd.time_s)
    assert stopper.state == State.TALKING and not stopper.following
    while crowd.time_s < 14.0:  # the recording has them walk off east at 9.4 s
        crowd.tick(0.05, 0.0)
    assert math.dist(stopper.position, (7.0, 1.6)) < 0.05 and stopper.left_s is None  # they stay to talk
    crowd.release(stopper.id)
    while stopper.left_s is None:
        crowd.tick(0.05, 0.0)
        assert crowd.time_s < 40.0
    assert crowd.hall.exits[stopper.exit].name == "east"  # the nearer exit
    assert 1 not in {v.track for v in crowd.visitors.values()}, "the recording does not bring them back"
    while 2 not in {v.track for v in crowd.visitors.values()}:
        crowd.tick(0.05, 0.0)
    passer = next(v for v in crowd.visitors.values() if v.track == 2)
    while passer.closest_m > 1.3:
        crowd.tick(0.05, 0.0)
    assert not crowd.greet(passer.id, crowd.time_s) and passer.bothered == 1 and passer.following
    before = passer.position
    crowd.tick(0.05, 0.0)
    step = 10.0 / len(PASSER) * FPS * 0.05  # on as recorded: 10 m in whole frames at about 1.3 m/s
    assert passer.position[0] - before[0] == pytest.approx(step, abs=1e-4)  # the file holds 0.1 mm


def test_jupedsims_walkers_go_round_a_recorded_person(tmp_path: Path, monkeypatch) -> None:
    standing = {1: (0.0, _stand((6.0, 3.0), 90.0))}  # in the middle of the floor for 90 s
    text = HALL.replace("[0, 1]\nto = [0, 5]\nrate", "[0, 2.6]\nto = [0, 3.4]\nrate")

    def closest(twins: bool) -> tuple[float, int]:
        if not twins:
            monkeypatch.setattr(recorded, "TWIN_RANGE_M", -1.0)
        crowd = _crowd(_hall_file(tmp_path, standing, rate=240, text=text))
        nearest, past = math.inf, set()
        while crowd.time_s < 85.0:
            crowd.tick(0.05, 0.0)
            person = next(v for v in crowd.visitors.values() if v.following)
            for walker in crowd.visitors.values():
                if not walker.following:
                    nearest = min(nearest, math.dist(walker.position, person.position))
                    if walker.position[0] > 7.0:
                        past.add(walker.id)
        return nearest, len(past)

    nearest, past = closest(twins=True)
    assert past >= 3 and nearest >= 0.4 - 0.05  # two bodies' radii, less what a tick's steering allows
    assert closest(twins=False)[0] < 0.3  # without their twins, the walkers would walk through them


def test_the_summary_counts_recorded_people_near_the_station_and_those_bothered() -> None:
    def v(i: int, closest: float, bothered: int, greeted: list[float]) -> dict:
        return {"id": i, "kind": "recorded", "entered_s": 0.0, "queued_s": None, "wanted_s": None,
                "greeted_s": greeted, "left_s": 50.0, "response_s": 0.0, "track": i, "closest_m": closest,
                "bothered": bothered}

    visitors = [v(0, 1.0, 1, [5.0]), v(1, 3.4, 0, []), v(2, 3.6, 0, []), v(3, 2.0, 0, []), v(4, 0.8, 2, [1.0, 9.0])]
    s = summary(visitors, [], 1.0)
    # within 3.5 m: 0, 1, 3 and 4; bothered: 0 and 4
    assert s["recorded"] == 4 and s["recorded_greeted"] == 0.5
    assert summary(visitors[2:3], [], 1.0)["recorded_greeted"] is None


# -- one line for a mistake ---------------------------------------------------------------------------------
@pytest.mark.parametrize("change, key, message", [
    (('file = "people.txt"', 'file = "nobody.txt"'), "recording.file", "no recording at"),
    (("frames_per_s = 10\n", ""), "recording.frames_per_s", "must be a number"),
    (('format = "trajnet"', 'format = "edinburgh-forum"'), "recording.frames_per_s", "fixes its frame rate"),
    (('format = "trajnet"', 'format = "csv"'), "recording.format", "must be one of"),
    (("frames_per_s = 10\n", "frames_per_s = 10\nspeed = 2\n"), "recording.speed", "unknown key"),
    (("frames_per_s = 10\n", "frames_per_s = 10\norigin = [6, 6]\n"), "recording",
     "the recording does not fit the hall: person 1 at 0.0 s, at [13.00, 11.00] on the floor, is off the floor"),
])
def test_a_bad_recording_table_is_one_line_naming_the_key(tmp_path: Path, change, key, message) -> None:
    file = _hall_file(tmp_path)
    old, new = change
    text = file.read_text()
    assert old in text
    file.write_text(text.replace(old, new, 1))
    with pytest.raises(HallFileError) as err:
        load_hall(file)
    assert f": {key}: " in str(err.value) and message in str(err.value) and "\n" not in str(err.value), err.value


def test_a_recording_through_pepper_or_with_a_bad_line_is_one_line(tmp_path: Path) -> None:
    through = {1: (0.0, _walk((1, 0.6), (11, 0.6), 1.0))}  # along the station's own line, 1 m/s from x = 1
    # first within Pepper's base and a body's radius (0.35 + 0.2 m) of [7, 0.6] at x = 6.5, 5.5 s in
    with pytest.raises(HallFileError, match=r"person 1 at 5\.5 s, at \[6\.50, 0\.60\] on the floor, walks "
                                            r"through Pepper's station"):
        load_hall(_hall_file(tmp_path, through))
    file = _hall_file(tmp_path)
    (tmp_path / "people.txt").write_text("0 1 7.0 5.0\n1 1 seven 4.9\n")
    with pytest.raises(HallFileError) as err:
        load_hall(file)
    assert str(err.value).startswith(f"{tmp_path / 'people.txt'}:2: ") and "\n" not in str(err.value)


def test_the_cli_refuses_a_missing_recording_in_one_line_and_writes_nothing(tmp_path: Path) -> None:
    file = _hall_file(tmp_path)
    (tmp_path / "people.txt").unlink()
    done = subprocess.run([sys.executable, "-m", "pepper_mj", "hall", "--hall", str(file), "--policy",
                           "builtin:scripted", "--out", str(tmp_path / "out")], capture_output=True, text=True,
                          timeout=120)
    assert done.returncode == 2 and done.stderr.count("\n") == 1 and "recording.file" in done.stderr, done.stderr
    assert not (tmp_path / "out").exists()


# -- the robot among recorded people --------------------------------------------------------------------------
def test_a_recorded_hall_gives_the_same_json_on_serial_and_local_engines(tmp_path: Path) -> None:
    file = _hall_file(tmp_path, rate=60, extra="loop = true\n")
    outs = []
    for engine in ("serial", "local"):
        out = tmp_path / engine
        done = subprocess.run([sys.executable, "-m", "pepper_mj", "hall", "--hall", str(file), "--policy",
                               "builtin:scripted", "--hours", "0.02", "--seed", "5", "--engine", engine, "--out",
                               str(out), "--json", str(tmp_path / f"{engine}.json"), "--no-progress"],
                              capture_output=True, text=True, timeout=300)
        assert done.returncode == 0, done.stderr
        outs.append((out / "hall.json").read_text())
    assert outs[0] == outs[1]
    result = json.loads(outs[0])
    near = [v for v in result["visitors"] if v["kind"] == "recorded" and v["closest_m"] <= 3.5]
    assert result["summary"]["recorded"] == len(near) >= 4  # the tracks near Pepper in 72 s, once each


@pytest.mark.parametrize("name", ["eth", "students03", "zara02", "forum"])
def test_the_shipped_recorded_halls_fit_their_recordings(name: str) -> None:
    file = ROOT / "halls" / "recorded" / f"{name}.toml"
    if not SHARED.is_dir():
        pytest.skip(f"the shared recordings are not at {SHARED} (docs/hall-files.md says where to get them)")
    hall = load_hall(file)
    replay = hall.recording
    assert replay is not None and replay.loop and len(replay.tracks) > 150
    near = np.hypot(replay.x - hall.pepper[0], replay.y - hall.pepper[1])
    assert near.min() >= 0.55 and (near < 3.5).any()  # nobody walked through the station; people pass it


@pytest.mark.slow
def test_two_hours_of_a_recorded_hall_give_the_same_json_on_every_engine(tmp_path: Path) -> None:
    """ETH's entrance, looped, as `pepper-mj hall` runs it on serial, local and Ray (two one-hour shards)."""
    pytest.importorskip("ray")
    if not SHARED.is_dir():
        pytest.skip(f"the shared recordings are not at {SHARED} (docs/hall-files.md says where to get them)")
    texts = []
    for engine in ("serial", "local", "ray"):
        out = tmp_path / engine
        done = subprocess.run([sys.executable, "-m", "pepper_mj", "hall", "--hall", str(ROOT / "halls" / "recorded" /
                               "eth.toml"), "--policy", "builtin:default", "--hours", "2", "--seed", "21", "--engine",
                               engine, "--out", str(out), "--no-progress"], capture_output=True, text=True,
                              timeout=1800)
        assert done.returncode == 0, done.stderr
        texts.append((out / "hall.json").read_text())
    assert texts[0] == texts[1] == texts[2]
    summary = json.loads(texts[0])["summary"]
    assert summary["hours"] == 2 and summary["recorded"] > 1000  # the 13-minute recording nine times over
