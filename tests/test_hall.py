"""A day in the hall: hall files and their one-line errors, JuPedSim's people doing what their kind
does, the owner's figures against hand-counted records, and the robot serving a hall in MuJoCo."""

from __future__ import annotations

import json
import math
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("jupedsim")

from pepper_mj.hall.crowd import Crowd  # noqa: E402
from pepper_mj.hall.figures import combined, summary, wait_s  # noqa: E402
from pepper_mj.hall.hall_files import HallFileError, bundled_halls  # noqa: E402
from pepper_mj.hall.halls import load_hall  # noqa: E402
from pepper_mj.hall.world import HallWorld, hall_world  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
GOOD = (ROOT / "halls" / "shop.toml").read_text()


def _hall(tmp_path: Path, text: str, name: str = "hall.toml") -> Path:
    file = tmp_path / name
    file.write_text(text)
    return file


def test_the_bundled_halls_load_and_the_format_page_shows_a_valid_one(tmp_path: Path) -> None:
    assert set(bundled_halls()) == {"shop", "corridor", "museum"}
    for name in bundled_halls():
        hall = load_hall(name)
        assert hall.arrivals_per_hour > 0 and hall.entrances and hall.exits
    page = (ROOT / "docs" / "hall-files.md").read_text()
    block = re.search(r"```toml\n(.*?)```", page, re.S).group(1)
    assert load_hall(_hall(tmp_path, block)).name == "shop entrance"


def test_shares_written_to_six_decimals_are_drawn_from_as_they_are(tmp_path: Path) -> None:
    """Shares that sum to 1 within the file's 1e-6 (0.476723 + 0.404097 + 0.119181 + ...) are drawn from
    without numpy refusing them: they are normalised once read."""
    text = GOOD.replace("passer_by = 0.70\nvisitor = 0.15\ncaller = 0.10\nchild = 0.05",
                        "passer_by = 0.476723\nvisitor = 0.404097\ncaller = 0.119181\nchild = 0.0")
    hall = load_hall(_hall(tmp_path, text))
    assert abs(sum(hall.traffic.shares.values()) - 1.0) < 1e-12
    kinds = list(hall.traffic.shares)
    np.random.default_rng(0).choice(kinds, p=[hall.traffic.shares[k] for k in kinds])


@pytest.mark.parametrize("change, line, message", [
    (("[10, 8], [0, 8], [0, 0]]", "[10, 8], [0, 8]]"), 4, "floor: the polygon is not closed"),
    (("from = [0, 2]\nto = [0, 4]\nrate", "from = [-1, 2]\nto = [0, 4]\nrate"), 15,
     "entrance[0].from: the entrance 'street door' at [-1.0, 2.0] is not on the floor's edge (1.00 m away)"),
    (("at = [4.0, 5.5]", "at = [0.1, 5.5]"), 10, "pepper.at: Pepper at [0.1, 5.5] stands in or outside a wall"),
    (("at = [4.0, 5.5]", "at = [8.0, 6.5]"), 10, "pepper.at: Pepper at [8.0, 6.5] stands in the counter"),
    (("rate_per_hour = 90", "rate_per_hour = -5"), 17, "entrance[0].rate_per_hour: the rate is negative (-5)"),
    (("passer_by = 0.70", "passer_by = 0.60"), 35, "traffic: the shares of"),
])
def test_a_bad_hall_file_is_one_line_naming_the_file_line_and_key(tmp_path, change, line, message) -> None:
    old, new = change
    assert old in GOOD
    file = _hall(tmp_path, GOOD.replace(old, new, 1))
    with pytest.raises(HallFileError) as err:
        load_hall(file)
    text = str(err.value)
    assert text.startswith(f"{file}:{line}: {message}"), text
    assert "\n" not in text


def test_the_cli_refuses_a_bad_hall_in_one_line_before_any_work(tmp_path: Path) -> None:
    file = _hall(tmp_path, GOOD.replace("rate_per_hour = 90", "rate_per_hour = -5"))
    done = subprocess.run([sys.executable, "-m", "pepper_mj", "hall", "--hall", str(file), "--policy",
                           "builtin:scripted", "--out", str(tmp_path / "out")], capture_output=True, text=True,
                          timeout=120)
    assert done.returncode == 2 and done.stderr.count("\n") == 1 and "rate is negative" in done.stderr
    assert not (tmp_path / "out" / "hall.json").exists()


def _only(kind: str, tmp_path: Path, rate: int = 240) -> Path:
    shares = "\n".join(f"{k} = {1.0 if k == kind else 0.0}" for k in
                       ("passer_by", "visitor", "caller", "child", "seated"))
    text = re.sub(r"\[traffic\].*", f"[traffic]\n{shares}\npatience_s = [30, 30]\n", GOOD, flags=re.S)
    return _hall(tmp_path, text.replace("rate_per_hour = 90", f"rate_per_hour = {rate}"), f"{kind}.toml")


def _run(crowd: Crowd, seconds: float, gaze_deg: float = 0.0) -> None:
    for _ in range(int(seconds / 0.02)):
        crowd.tick(0.02, gaze_deg)


def test_passers_by_cross_to_the_other_door_and_never_stop(tmp_path: Path) -> None:
    hall = load_hall(_only("passer_by", tmp_path))
    crowd = Crowd(hall, np.random.default_rng(1), np.random.default_rng(2))
    _run(crowd, 120.0)
    assert len(crowd.gone) >= 3
    for visitor in crowd.gone:
        assert visitor.wanted_s is None and hall.exits[visitor.exit].name == "to the shelves"
        # across the 10 m floor from 0.25 m inside the door to the exit's 0.4 m area, at 1.4 m/s at most
        assert visitor.left_s - visitor.entered_s > (10.0 - 0.25 - 0.4) / 1.4


def test_a_passer_by_who_pauses_stands_a_while_away_from_the_robot_then_walks_on(tmp_path: Path) -> None:
    text = _only("passer_by", tmp_path).read_text().replace(
        "patience_s", "pause_share = 1.0\npause_s = [6, 6]\nwalking_mps = [1.2, 1.2]\npatience_s")
    hall = load_hall(_hall(tmp_path, text, "pausing.toml"))
    crowd = Crowd(hall, np.random.default_rng(5), np.random.default_rng(6))
    paused: dict[int, list[float]] = {}
    for _ in range(int(90 / 0.05)):
        crowd.tick(0.05, 0.0)
        for visitor in crowd.visitors.values():
            if visitor.state == "paused":
                paused.setdefault(visitor.id, []).append(crowd.time_s)
                assert math.dist(visitor.position, hall.pepper) >= 2.5 - 0.1  # beyond the robot's reach
                assert crowd.sim.agent(visitor.agent).model.desired_speed == 1.2
    gone = [v for v in crowd.gone if v.id in paused]
    assert len(gone) >= 3 and all(v.wanted_s is None and not v.greeted_s for v in gone)
    for visitor in gone:  # 6 s, sampled every tick, then on to the shelves
        assert max(paused[visitor.id]) - min(paused[visitor.id]) == pytest.approx(6.0, abs=0.06)
        assert hall.exits[visitor.exit].name == "to the shelves"


def test_a_visitor_stops_in_front_of_pepper_facing_it_then_leaves_when_patience_ends(tmp_path: Path) -> None:
    hall = load_hall(_only("visitor", tmp_path, rate=30))
    crowd = Crowd(hall, np.random.default_rng(3), np.random.default_rng(4))
    while not any(v.state == "waiting" for v in crowd.visitors.values()):
        _run(crowd, 1.0)
        assert crowd.time_s < 600
    visitor, person = next((v, p) for v, p in crowd.people() if v.state == "waiting")
    assert 0.6 - 0.3 <= person.distance_m <= 1.2 + 0.3 and abs(person.azimuth_deg) <= 30.0
    assert person.facing_deg == 0.0 and not person.speaking
    assert crowd.wanting() and crowd.wanting()[0].id == visitor.id
    _run(crowd, 40.0)  # patience 30 s
    assert visitor.state in ("leaving", "gone") and not visitor.greeted_s


def test_a_caller_calls_in_bursts_and_walks_up_once_the_robot_looks_at_them(tmp_path: Path) -> None:
    hall = load_hall(_only("caller", tmp_path, rate=30))
    crowd = Crowd(hall, np.random.default_rng(5), np.random.default_rng(6))
    while not any(v.state == "calling" for v in crowd.visitors.values()):
        _run(crowd, 0.5, gaze_deg=179.0)
        assert crowd.time_s < 600
    caller = next(v for v in crowd.visitors.values() if v.state == "calling")
    speaking = []
    for _ in range(300):  # 6 s looking elsewhere: bursts of speech with silences between
        crowd.tick(0.02, gaze_deg=_away(crowd, caller))
        speaking.append(caller.speaking)
    assert any(speaking) and not all(speaking)
    bearing = crowd.bearing_deg(tuple(crowd.sim.agent(caller.agent).position))
    _run(crowd, 10.0, gaze_deg=bearing)
    person = next(p for v, p in crowd.people() if v.id == caller.id)
    assert caller.state == "waiting" and person.distance_m < 1.5 and not caller.speaking


@pytest.mark.parametrize("kind", ["visitor", "caller"])
def test_who_comes_while_the_robot_talks_waits_in_line_then_steps_up_first_come_first(tmp_path, kind) -> None:
    hall = load_hall(_only(kind, tmp_path, rate=240))
    crowd = Crowd(hall, np.random.default_rng(7), np.random.default_rng(8))
    for _ in range(int(90.0 / 0.02)):  # the robot talks to someone for 90 s
        crowd.tick(0.02, 0.0, busy=True)
    queued = [(v, p) for v, p in crowd.people() if v.state == "queued"]
    assert len(queued) >= 3 and not crowd.wanting()
    for visitor, person in queued:  # outside the conversation's space, facing the robot, silent
        assert 1.8 - 0.3 <= person.distance_m <= 4.0 + 0.3 and person.facing_deg == 0.0 and not person.speaking
        assert visitor.wanted_s is None
    line = crowd.in_line()
    assert [v.queued_s for v in line] == sorted(v.queued_s for v in line)
    first = line[0]
    for _ in range(int(15.0 / 0.02)):  # free, and looking elsewhere: the first steps up, the others wait
        crowd.tick(0.02, 179.0)
    assert [v.id for v in crowd.wanting()] == [first.id] and first.wanted_s is not None
    shifted = first.record(3600.0)  # an hour's shard: every clock time on the run's clock
    assert all(shifted[k] == round(getattr(first, k) + 3600.0, 2) for k in ("entered_s", "queued_s", "wanted_s"))
    assert all(v.state == "queued" and v.wanted_s is None for v in line[1:] if v.id in crowd.visitors)
    if kind == "visitor":
        person = next(p for v, p in crowd.people() if v.id == first.id)
        assert first.state == "waiting" and person.distance_m <= 1.2 + 0.3


def _away(crowd: Crowd, visitor) -> float:
    return crowd.bearing_deg(tuple(crowd.sim.agent(visitor.agent).position)) + 90.0


def test_the_owners_figures_match_a_hand_count() -> None:
    v = lambda i, kind, wanted, greeted, free=0.0, line=None: {  # noqa: E731
        "id": i, "kind": kind, "entered_s": 0.0, "queued_s": line, "wanted_s": wanted, "greeted_s": greeted,
        "left_s": 100.0, "response_s": free}
    visitors = [v(0, "visitor", 10.0, [12.0], 2.0, line=4.0), v(1, "visitor", 20.0, []),
                v(2, "caller", 30.0, [40.0, 90.0], 4.0), v(3, "passer_by", None, [50.0]), v(4, "passer_by", None, []),
                v(5, "child", None, [60.0]), v(6, "visitor", None, [], line=70.0)]
    greetings = [{"visitor": 0, "wrong": False}, {"visitor": 2, "wrong": False}, {"visitor": 3, "wrong": True},
                 {"visitor": 5, "wrong": False}, {"visitor": 2, "wrong": False}, {"visitor": 2, "wrong": False}]
    s = summary(visitors, greetings, 1.0)
    # wanted: 0, 1, 2 (stopped or called) and 5 (greeted walking up); greeted 0, 2, 5; waits 2, 10, 0
    assert (s["wanted"], s["left_ungreeted"]) == (4, 1) and s["greeted_wanted"] == 0.75
    assert s["wait_p50_s"] == 2.0 and math.isclose(s["wait_p90_s"], 2.0 + 0.8 * 8.0)
    # the caller waited 10 s, 6 of them while the robot talked to someone else: responses 2, 4, 0
    assert s["response_p50_s"] == 2.0 and math.isclose(s["response_p90_s"], 2.0 + 0.8 * 2.0)
    # visitor 0 joined the line 6 s before stopping in front; visitor 6 left the line: waits with it 8, 10, 0
    assert (s["stood_in_line"], s["left_the_line"]) == (2, 1)
    assert s["wait_with_line_p50_s"] == 8.0 and math.isclose(s["wait_with_line_p90_s"], 8.0 + 0.8 * 2.0)
    assert (s["passers_by"], s["passers_by_greeted"]) == (2, 0.5)
    assert math.isclose(s["wrong_person"], 1 / 6) and s["greeted_twice"] == 1 and s["greeted_twice_in_a_row"] == 1


def test_one_greeted_from_the_line_waited_from_joining_it_not_zero() -> None:
    record = {"id": 0, "kind": "visitor", "entered_s": 0.0, "queued_s": 75.0, "wanted_s": None,
              "greeted_s": [80.0], "left_s": 100.0, "response_s": 0.0}
    assert wait_s(record) == 5.0
    assert wait_s({**record, "queued_s": None}) == 0.0  # greeted as they walked up


def test_an_hours_visitors_are_its_own_so_greetings_in_a_row_do_not_span_two_hours() -> None:
    record = {"id": 0, "kind": "visitor", "entered_s": 0.0, "queued_s": None, "wanted_s": 1.0, "greeted_s": [2.0],
              "left_s": 30.0, "response_s": 1.0}
    hour = {"visitors": [record], "greetings": [{"visitor": 0, "wrong": False}], "seconds": 3600.0,
            "pool_overflow": 0.0}
    both = combined([{**hour, "hour": 0}, {**hour, "hour": 1}])  # visitor 0 of each hour: two people
    assert both["greetings"] == 2 and both["greeted_twice_in_a_row"] == 0 and both["greeted_twice"] == 0


def test_a_greeting_is_wrong_for_whoever_waited_when_it_began_not_for_who_came_meanwhile(tmp_path: Path) -> None:
    hall = load_hall(_only("visitor", tmp_path, rate=30))
    scene = HallWorld(hall, 3, hall_world(hall).world_config())
    while not scene.crowd.wanting():
        scene.crowd.tick(0.02, 0.0)
        assert scene.crowd.time_s < 600
    stopped = scene.crowd.wanting()[0]
    scene.greet(None, stopped.wanted_s - 0.5)  # begun before they stopped in front
    scene.greet(None, stopped.wanted_s)
    early, late = scene.greetings
    assert (early.wrong, early.waiting) == (False, []) and (late.wrong, late.waiting) == (True, [stopped.id])


def test_the_robot_serves_a_hall_in_mujoco_and_greets_the_visitor(tmp_path: Path) -> None:
    out = tmp_path / "out"
    done = subprocess.run([sys.executable, "-m", "pepper_mj", "hall", "--hall", str(_only("visitor", tmp_path, 60)),
                           "--policy", "builtin:scripted", "--hours", "0.03", "--seed", "3", "--out", str(out),
                           "--no-progress"], capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    result = json.loads((out / "hall.json").read_text())
    s = result["summary"]
    assert s["wanted"] >= 1 and s["greeted_wanted"] > 0 and s["wrong_person"] == 0.0
    assert result["greetings"] and all(g["answered"] and g["kind"] == "visitor" for g in result["greetings"])
    # whoever was not greeted came while the robot talked to someone else (a conversation holds it)
    talks = [(g["time_s"], next(v["left_s"] for v in result["visitors"] if v["id"] == g["visitor"]))
             for g in result["greetings"]]
    for visitor in result["visitors"]:
        if not visitor["greeted_s"]:
            assert any(start <= visitor["wanted_s"] <= end for start, end in talks), visitor
    assert (out / "timeline.png").stat().st_size > 10_000 and "timeline.png" in (out / "report.md").read_text()
    imageio = pytest.importorskip("imageio.v2")
    with imageio.get_reader(out / "busiest.mp4") as film:
        meta, first = film.get_meta_data(), film.get_data(0)
    # the run's 108 s sampled every 0.5 s, at four times speed: 216 frames at 8 per second
    assert meta["fps"] == 8.0 and meta["duration"] * meta["fps"] >= 200 and first.shape[0] % 16 == 0
