"""Hall files that pass their own checks but crash JuPedSim or mean nothing are refused before any work,
with the file, the line and the key; and a property: any hall file either serves to the end with every
arrival accounted for, or is refused in one line."""

from __future__ import annotations

import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("jupedsim")

import jupedsim as jps  # noqa: E402
import shapely  # noqa: E402
from hypothesis import HealthCheck, given, settings  # noqa: E402
from hypothesis import strategies as st  # noqa: E402

from pepper_mj.hall.crowd import DT_S, GIVE_UP_LEAVING_S  # noqa: E402
from pepper_mj.hall.hall_files import HallFileError, Traffic  # noqa: E402
from pepper_mj.hall.halls import load_hall  # noqa: E402
from pepper_mj.hall.moments import FRAME_S, StandIn, StandInPolicy  # noqa: E402
from pepper_mj.hall.visitors import BODY_RADIUS_M  # noqa: E402
from pepper_mj.hall.walkable import door_area, walkable_area  # noqa: E402
from pepper_mj.scenes.dicts import scene_from_dict  # noqa: E402
from pepper_mj.service.loop import SIMULATED, run_loop  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
SHOP = (ROOT / "halls" / "shop.toml").read_text()
FLOOR = "floor = [[0, 0], [10, 0], [10, 8], [0, 8], [0, 0]]"


@pytest.mark.parametrize("old, new, line, message", [
    (FLOOR, "floor = [[0,0],[10,0],[10,8],[0,8],[0,2],[12,2],[12,4],[0,4],[0,0]]", 4,
     "floor: the floor's outline crosses or touches itself"),
    (FLOOR, "floor = [[0,0],[10,0],[10,8],[5,8],[5,12],[5,8],[0,8],[0,0]]", 4, "floor: the floor's outline crosses"),
    ("at = [4.0, 5.5]", "at = [0.4, 3.0]", 15, "entrance[0].from: Pepper stands in the doorway of 'street door'"),
    ("from = [7, 6]\nto = [9.5, 7]", "from = [8.5, 0.5]\nto = [9.9, 4.5]", 26,
     "exit[1].from: nobody can pass through 'to the shelves'"),
    ("from = [7, 6]\nto = [9.5, 7]", "from = [6, 0.01]\nto = [6.5, 7.99]", 4, "floor: a walker (0.4 m across) cannot"),
    ("at = [4.0, 5.5]", "at = [0.45, 6.0]", 10, "pepper.at: nobody can stand in front of Pepper"),
    ("passer_by = 0.70", "passer_by = 0.60\nseated = 0.10", 37, "traffic.seated: seated visitors need somewhere"),
    ("from = [7, 6]\nto = [9.5, 7]", "from = [7, 6]\nto = [7, 7]", 32, "furniture[0].to: the counter is 0.00 x 1.00 m"),
    ("from = [0, 2]\nto = [0, 4]\nrate", "from = [0, 2]\nto = [10, 4]\nrate", 16,
     "entrance[0].to: the entrance 'street door' runs across the floor or round a corner"),
    ("from = [0, 2]\nto = [0, 4]\nrate", "from = [0, 7]\nto = [1, 8]\nrate", 16, "entrance[0].to: the entrance"),
    ("name = \"shop entrance\"", f"name = \"{'x' * 100_000}\"", 3, "name: must be printable and at most 200"),
])
def test_a_hall_jupedsim_cannot_walk_or_that_means_nothing_is_refused_in_one_line(tmp_path: Path, old: str,
                                                                                   new: str, line: int,
                                                                                   message: str) -> None:
    assert old in SHOP
    file = tmp_path / "bad.toml"
    file.write_text(SHOP.replace(old, new, 1))
    with pytest.raises(HallFileError) as refused:
        load_hall(file)
    assert str(refused.value).startswith(f"{file}:{line}: {message}"), refused.value
    assert "\n" not in str(refused.value)


def test_furniture_flush_against_a_wall_is_furniture_and_the_cli_refuses_before_any_work(tmp_path: Path) -> None:
    flush = tmp_path / "flush.toml"
    flush.write_text(SHOP.replace("from = [7, 6]\nto = [9.5, 7]", "from = [7, 7]\nto = [9.5, 8]"))
    assert load_hall(flush).furniture[0].high == (9.5, 8.0)
    bad = tmp_path / "selfx.toml"
    bad.write_text(SHOP.replace(FLOOR, "floor = [[0,0],[10,0],[10,8],[0,8],[0,2],[12,2],[12,4],[0,4],[0,0]]"))
    for command in (["hall", "--hall", str(bad), "--policy", "builtin:scripted", "--out", str(tmp_path / "out")],
                    ["train", "--init", "builtin:default", "--hall", str(bad), "--out", str(tmp_path / "run")]):
        done = subprocess.run([sys.executable, "-m", "pepper_mj", *command], capture_output=True, text=True,
                              timeout=120)
        assert done.returncode == 2 and done.stderr.count("\n") == 1 and "selfx.toml:4: floor:" in done.stderr
        assert not (tmp_path / "out").exists() and not (tmp_path / "run").exists()


GAP = (6.0, 6.5, 2.41, 2.59)
"""A gap of 0.18 m between two pieces of furniture, across the straight way from the street door to the shelves."""


@pytest.mark.parametrize("walkable", ["ours", "floor less furniture"])
def test_a_walker_goes_round_a_gap_narrower_than_a_walker(tmp_path: Path, walkable: str) -> None:
    x0, x1, y0, y1 = GAP
    file = tmp_path / "gap.toml"
    file.write_text(SHOP + f"""
[[furniture]]
from = [{x0}, 0]
to = [{x1}, {y0}]

[[furniture]]
from = [{x0}, {y1}]
to = [{x1}, 5]
""")
    hall = load_hall(file)
    area = walkable_area(hall)
    if walkable != "ours":  # what JuPedSim was given before: it routes into the gap and the walker stands there
        area = shapely.Polygon(hall.floor).difference(shapely.union_all(
            [shapely.box(*f.low, *f.high) for f in hall.furniture] + [shapely.Point(hall.pepper).buffer(0.35)]))
    sim = jps.Simulation(model=jps.CollisionFreeSpeedModel(), geometry=area, dt=DT_S)
    exit_stage = sim.add_exit_stage(door_area(hall.exits[1], area))
    journey = sim.add_journey(jps.JourneyDescription([exit_stage]))
    sim.add_agent(jps.CollisionFreeSpeedModelAgentParameters(position=(1.0, 2.5), journey_id=journey,
                                                             stage_id=exit_stage, desired_speed=1.2,
                                                             radius=BODY_RADIUS_M))
    closest = math.inf
    for _ in range(round(60.0 / DT_S)):
        sim.iterate()
        if not sim.agent_count():
            break
        x, y = next(iter(sim.agents())).position
        if x0 - 0.3 <= x <= x1 + 0.3:
            closest = min(closest, abs(y - 0.5 * (y0 + y1)))
    if walkable == "ours":
        assert not sim.agent_count(), "the walker never reached the shelves"
        assert closest > BODY_RADIUS_M + (y1 - y0) / 2, f"the walker passed {closest:.2f} m from the gap's middle"
    else:
        assert sim.agent_count(), "JuPedSim no longer routes into a gap narrower than a walker: drop the opening"


@pytest.mark.parametrize("obstacle, message", [
    ({"center": [0, 0, 0.5], "size": [0.6, 0.6, 0.5]}, "scene.obstacles[0]: encloses the robot"),
    ({"center": [2.0, 0, 1.0], "size": [0.3, 0.3, 1.0]}, "scene.obstacles[0]: encloses person 0"),
])
def test_an_obstacle_enclosing_the_robot_or_a_person_is_refused(obstacle: dict, message: str) -> None:
    with pytest.raises(ValueError, match=message.replace("[", r"\[").replace("]", r"\]")):
        scene_from_dict({"people": [{"azimuth_deg": 0, "distance_m": 2.0}], "obstacles": [obstacle]})


# -- the property: a hall file serves to the end, everyone accounted for, or is refused in one line --------------
def _point(draw, width: float, depth: float, margin: float = 0.0) -> list[float]:
    return [round(draw(st.floats(margin, width - margin)), 2), round(draw(st.floats(margin, depth - margin)), 2)]


@st.composite
def hall_files(draw) -> str:
    """A hall file: half of them as a user would write one (a rectangle, doors along its walls, furniture of
    some size, Pepper well inside), the others with one thing drawn anywhere (a polygon that may cross
    itself, a door anywhere and of any width, furniture of any size, Pepper by a wall); any traffic."""
    hostile = draw(st.sampled_from(["none", "none", "none", "floor", "door", "furniture", "pepper"]))
    w, d = draw(st.floats(2.0, 20.0)), draw(st.floats(2.0, 15.0))
    corners = [[0.0, 0.0], [w, 0.0], [w, d], [0.0, d]]
    if hostile == "floor":
        corners = [_point(draw, w, d) for _ in range(draw(st.integers(3, 7)))]
    floor = [*corners, corners[0]]

    def door(kind: str) -> str:
        a, b = draw(st.sampled_from(list(zip(corners, [*corners[1:], corners[0]], strict=True))))
        length = max(((b[0] - a[0]) ** 2 + (b[1] - a[1]) ** 2) ** 0.5, 1e-6)
        width = min(draw(st.floats(0.1 if hostile == "door" else 0.8, 3.0)) / length, 1.0)
        s = draw(st.floats(0.0, 1.0 - width))
        point = lambda f: [round(a[0] + f * (b[0] - a[0]), 2), round(a[1] + f * (b[1] - a[1]), 2)]  # noqa: E731
        ends = (point(s), point(s + width))
        if hostile == "door" and draw(st.booleans()):
            ends = (_point(draw, w, d), _point(draw, w, d))
        rate = f"\nrate_per_hour = {draw(st.integers(30, 600))}" if kind == "entrance" else ""
        return f"[[{kind}]]\nfrom = {ends[0]}\nto = {ends[1]}{rate}\n"

    def piece() -> str:
        low = _point(draw, w, d)
        least = 0.0 if hostile == "furniture" else 0.3
        high = [round(low[0] + draw(st.floats(least, 3.0)), 2), round(low[1] + draw(st.floats(least, 3.0)), 2)]
        if hostile != "furniture":  # within the floor, as one would draw it
            low = [min(low[0], w - least), min(low[1], d - least)]
            high = [min(max(high[0], low[0] + least), w), min(max(high[1], low[1] + least), d)]
        return f"[[furniture]]\nfrom = {low}\nto = {high}\nseats = {str(draw(st.booleans())).lower()}\n"

    shares = np.array([draw(st.floats(0.0, 1.0)) for _ in range(5)]) + 1e-9
    if draw(st.booleans()):
        shares[4] = 0.0  # nobody comes to sit
    shares = np.round(shares / shares.sum(), 6)
    shares[0] += 1.0 - shares.sum()
    kinds = ("passer_by", "visitor", "caller", "child", "seated")
    traffic = "\n".join(f"{k} = {max(float(v), 0.0):.6f}" for k, v in zip(kinds, shares, strict=True))
    doors = "".join(door("entrance") for _ in range(draw(st.integers(1, 2)))) + "".join(
        door("exit") for _ in range(draw(st.integers(1, 2))))
    furniture = "".join(piece() for _ in range(draw(st.integers(0, 3))))
    pepper = _point(draw, w, d, 0.0 if hostile == "pepper" else min(1.5, w / 2 - 0.1, d / 2 - 0.1))
    return (f"floor = {floor}\n[pepper]\nat = {pepper}\nfacing_deg = {draw(st.integers(-180, 180))}"
            f"\n{doors}{furniture}[traffic]\n{traffic}\npatience_s = [20, 40]\nconversation_s = [5, 10]\n")


OPEN_FRAMES = round(120.0 / FRAME_S)
"""The doors are open for the first two minutes."""


WALK_OUT_S = 120.0
"""Time enough to walk out of any drawn hall; well within the crowd's GIVE_UP_LEAVING_S, after which
it sends someone held on their way out by another way: a person trapped would then still leave."""
assert WALK_OUT_S < GIVE_UP_LEAVING_S


def served_frames(traffic: Traffic) -> int:
    """Then long enough for the last to come to sit as long as anyone there sits and to walk out."""
    return OPEN_FRAMES + round((max(traffic.seated_s) + WALK_OUT_S) / FRAME_S)


def _served_or_refused(tmp_path: Path, text: str) -> None:
    file = tmp_path / "drawn.toml"
    file.write_text(text)
    try:
        hall = load_hall(file)
    except HallFileError as refused:
        assert str(refused).startswith(f"{file}:") and "\n" not in str(refused)
        return
    stand_in = StandIn(hall, 0, frames=served_frames(hall.traffic))  # two minutes beside the robot's stand-in,
    crowd = stand_in.crowd                                            # then the doors closed: all leave

    def over() -> bool:
        crowd.closed = len(stand_in.frames) >= OPEN_FRAMES
        return (crowd.closed and not crowd.visitors) or stand_in.done()

    run_loop(stand_in, StandInPolicy(stand_in.rng, stand_in.clock.now), SIMULATED, clock=stand_in.clock, until=over)
    assert not crowd.visitors, f"people never left: {[v.state for v in crowd.visitors.values()]}"
    for visitor in crowd.gone:  # each greeted, or gone, or a passer-by: nobody trapped or lost
        assert visitor.left_s is not None and math.isfinite(visitor.left_s)


@pytest.mark.slow
@settings(max_examples=1000, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture,
                                                                   HealthCheck.too_slow])
@given(text=hall_files())
def test_any_hall_file_serves_to_the_end_or_is_refused_in_one_line(tmp_path: Path, text: str) -> None:
    _served_or_refused(tmp_path, text)


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(text=hall_files())
def test_a_few_drawn_hall_files_serve_to_the_end_or_are_refused(tmp_path: Path, text: str) -> None:
    _served_or_refused(tmp_path, text)
