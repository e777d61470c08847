"""The MuJoCo world's episodes as a robot, in process: each action is one world step, and the next
scene is staged after every INTERACT or RESET (or when an episode runs out of time)."""

from __future__ import annotations

from pepper_mj.actions import Action
from pepper_mj.scenes.cases import Case, episode_seed, paper_cases
from pepper_mj.service.robot import Reading, Robot
from pepper_mj.worlds import WorldSpec


class EpisodeRobot(Robot):
    """The cases' episodes in turn, each reset with its seed as an evaluation resets it."""

    def __init__(self, cases: list[Case] | None = None, seed: int = 0, world: WorldSpec | None = None) -> None:
        self.cases = cases or paper_cases()
        self.seed = seed
        self.env = (world or WorldSpec("mujoco")).make()
        self.records: list[dict] = []
        self._index = -1
        self._counts = [0] * len(self.cases)

    def connect(self) -> None:
        self._next_scene()

    def close(self) -> None:
        self.env.close()

    def reconnect(self) -> None:
        pass

    def _next_scene(self) -> None:
        self._index = (self._index + 1) % len(self.cases)
        case = self.cases[self._index]
        seed = episode_seed(self.seed, case.seed_key, self._counts[self._index])
        self._counts[self._index] += 1
        self.env.reset(seed=seed, options=case.options(seed))

    def read(self) -> Reading:
        return Reading(self.env.percept.obs, self.env.sim.time)

    def execute(self, action: Action) -> None:
        _, _, terminated, truncated, info = self.env.step(int(action))
        if terminated or truncated:
            scene = str(self.cases[self._index].key)
            self.records.append({"scene": scene, "outcome": str(info["outcome"]), "success": info["is_success"]})
            self._next_scene()

    def stop(self) -> None:
        pass
