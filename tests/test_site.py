"""Adapting a policy to a site: a hall's moments as episode scenes (targets by the hall's rule,
walkers where JuPedSim walked them), and fine-tuning that starts from a trained policy's weights."""

from __future__ import annotations

import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import torch

pytest.importorskip("jupedsim")

from pepper_mj_training.trainer import Trainer  # noqa: E402
from tiny_runs import tiny  # noqa: E402

from pepper_mj.hall.crowd import ARRIVED_M  # noqa: E402
from pepper_mj.hall.halls import load_hall  # noqa: E402
from pepper_mj.hall.moments import FRAME_S, WAYPOINT_EVERY, HallMoments  # noqa: E402
from pepper_mj.policy import SHIPPED  # noqa: E402
from pepper_mj.qnetwork import load_checkpoint  # noqa: E402
from pepper_mj.scenes.walking import bearing_point, walk  # noqa: E402
from pepper_mj.task import Outcome  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]


def _hall_of(tmp_path: Path, **shares: float) -> Path:
    """The bundled shop with only the kinds given."""
    text = (ROOT / "halls" / "shop.toml").read_text()
    kinds = ("passer_by", "visitor", "caller", "child")
    lines = [line for line in text.splitlines() if line.split(" = ")[0] not in kinds]
    at = lines.index("[traffic]") + 1
    lines[at:at] = [f"{kind} = {shares.get(kind, 0.0)}" for kind in kinds]
    file = tmp_path / "hall.toml"
    file.write_text("\n".join(lines) + "\n")
    return file


def test_a_visitors_moment_names_the_visitor_standing_in_front_as_the_one_to_greet(tmp_path: Path) -> None:
    moments = HallMoments(load_hall(_hall_of(tmp_path, visitor=1.0)), seed=3, seconds=900.0)
    rng = np.random.default_rng(0)
    wanted = [s for s in (moments.sample(rng) for _ in range(200)) if s.target is not None]
    assert len(wanted) > 60
    for scene in wanted:
        person = scene.people[scene.target]
        assert scene.expected is Outcome.INTERACTED
        if person.waypoints:  # walking up: they stop where visitors stand, and the robot must wait for them
            assert scene.keep_waiting
            azimuth, distance = person.waypoints[-1]
        else:
            azimuth, distance = person.azimuth_deg, person.distance_m
            assert not scene.keep_waiting and person.facing_deg == 0.0
        # where visitors stand: 0.6-1.2 m, within 30 deg, arrived within ARRIVED_M of the spot
        spot = bearing_point(float(np.clip(azimuth, -30.0, 30.0)), float(np.clip(distance, 0.6, 1.2)))
        assert math.dist(bearing_point(azimuth, distance), spot) <= ARRIVED_M + 0.1


def test_passers_by_are_nobody_to_greet_and_walk_where_jupedsim_walked_them(tmp_path: Path) -> None:
    moments = HallMoments(load_hall(_hall_of(tmp_path, passer_by=1.0)), seed=4, seconds=900.0)
    assert not moments.starts[True]
    rng = np.random.default_rng(1)
    for _ in range(50):
        scene = moments.sample(rng)
        assert scene.target is None and scene.expected is Outcome.IDLE and scene.keep_waiting
        assert all(p.waypoints and not p.speaking for p in scene.people)
    start = moments.starts[False][0]
    scene = moments.scene_at(start)
    nearest = moments._near(start)[0]
    track = [f[nearest].person for f in moments.frames[start:] if nearest in f][: 4 * WAYPOINT_EVERY + 1]
    person = scene.people[0]
    assert (person.azimuth_deg, person.distance_m) == (track[0].azimuth_deg, track[0].distance_m)
    position, progress = bearing_point(person.azimuth_deg, person.distance_m), 0
    for step, truth in enumerate(track[1:], start=1):
        position, progress, _ = walk(person, position, progress, FRAME_S)
        if step % WAYPOINT_EVERY == 0:  # within a stride of where JuPedSim had them
            assert math.dist(position, bearing_point(truth.azimuth_deg, truth.distance_m)) < 0.6


def test_fine_tuning_starts_from_the_policys_own_weights(tmp_path: Path) -> None:
    base = Trainer(tiny(algorithm__episodes=10), tmp_path / "base")
    policy = base.run(progress=False, tensorboard=False)
    tuned = Trainer(tiny(init__policy=str(policy), algorithm__seed=5), tmp_path / "tuned")
    weights, _ = load_checkpoint(policy)
    for name, tensor in tuned.q.state_dict().items():
        assert torch.equal(tensor, weights["q"][name]) and torch.equal(tuned.target.state_dict()[name], tensor)
    with pytest.raises(ValueError, match=r"not this experiment's \[network\]"):
        Trainer(tiny(init__policy="builtin:default"), tmp_path / "other")
    with pytest.raises(ValueError, match="member 3 is not one"):
        Trainer(tiny(init__policy=str(policy), init__member=3), tmp_path / "third")


def _train(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "pepper_mj", "train", "--no-progress", "--no-tensorboard", *args],
                          capture_output=True, text=True, timeout=300)


def test_cli_fine_tunes_the_default_to_a_hall_and_refuses_bad_input_in_a_line(tmp_path: Path) -> None:
    out = tmp_path / "site"
    done = _train("--init", "builtin:default", "--hall", "corridor", "--episodes", "20", "--out", str(out))
    assert done.returncode == 0, done.stderr
    tensors, meta = load_checkpoint(out / "policy.pt")
    assert meta["config"]["site"]["hall"] == "corridor" and meta["config"]["init"]["policy"] == "builtin:default"
    assert meta["config"]["name"] == "site-corridor"
    shipped, _ = load_checkpoint(SHIPPED / "default.pt")  # no update before learning_starts: member 1 as shipped
    assert all(torch.equal(t, shipped["ensemble"][0][k]) for k, t in tensors["q"].items())
    for args, words in ((("--hall", str(tmp_path / "nowhere.toml")), "hall file"),
                        (("--init", "builtin:nothing", "--hall", "shop"), "unknown policy")):
        bad = _train(*args, "--episodes", "5", "--out", str(tmp_path / "bad"))
        assert bad.returncode == 2 and words in bad.stderr and "Traceback" not in bad.stderr
        assert len(bad.stderr.strip().splitlines()) == 1 and not (tmp_path / "bad").exists()


def test_a_fine_tuning_run_resumes_bit_identically(tmp_path: Path) -> None:
    site = {"site__hall": "corridor", "site__seconds": 600.0, "site__share": 0.7}
    whole = Trainer(tiny(algorithm__episodes=40, **site), tmp_path / "whole")
    whole.run(progress=False, tensorboard=False)
    half = Trainer(tiny(algorithm__episodes=20, **site), tmp_path / "half")
    half.run(progress=False, tensorboard=False)
    resumed = Trainer.resume(tmp_path / "half", episodes=40)
    resumed.run(progress=False, tensorboard=False)
    for name, tensor in whole.q.state_dict().items():
        assert torch.equal(tensor, resumed.q.state_dict()[name])
    assert (tmp_path / "whole" / "metrics.csv").read_text() == (tmp_path / "half" / "metrics.csv").read_text()
