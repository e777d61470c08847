"""The same hall behind the virtual Pepper: the deployment loop over real qi on loopback serves it,
the greeting goes to the person who came, and the conversation is part of the speech."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

qi = pytest.importorskip("qi")
pytest.importorskip("jupedsim")

from qi_peers import loop_in_thread, virtual_pepper, wait_for  # noqa: E402

from pepper_mj.hall.halls import load_hall  # noqa: E402
from pepper_mj.naoqi.qi_robot import QiRobot  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]


def test_the_loop_over_qi_greets_the_visitor_who_came_and_lets_them_talk(tmp_path: Path) -> None:
    shares = "passer_by = 0\nvisitor = 1\ncaller = 0\nchild = 0\nseated = 0\nconversation_s = [20, 20]\n"
    text = re.sub(r"\[traffic\].*", "[traffic]\n" + shares, (ROOT / "halls" / "shop.toml").read_text(), flags=re.S)
    file = tmp_path / "visitors.toml"
    file.write_text(text.replace("rate_per_hour = 90", "rate_per_hour = 120"))
    with virtual_pepper(hall=load_hall(file), time_factor=10.0, seed=3) as (robot, url):
        with loop_in_thread(QiRobot(url), "builtin:scripted", rate_hz=50.0):
            assert wait_for(lambda: robot.stager.world.greetings, 90.0), "a visitor was greeted"
            began = robot.now()
            assert wait_for(lambda: robot.now() - began > 25.0, 30.0)
        records = robot.stager.hall_records()
    first = records["greetings"][0]
    assert first["kind"] == "visitor" and first["answered"] and not first["wrong"]
    visitor = next(v for v in records["visitors"] if v["id"] == first["visitor"])
    assert visitor["wanted_s"] is not None and visitor["greeted_s"][0] == first["time_s"]
    # the speech held the loop for the 20 s conversation: no second command went to that visitor meanwhile
    assert all(g["time_s"] - first["time_s"] >= 20.0 for g in records["greetings"][1:])
