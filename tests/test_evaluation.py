"""Evaluation tallies, hand-computed."""

from __future__ import annotations

import pytest

from pepper_mj.evaluation import Evaluation, ScenarioStats
from pepper_mj.validate import pooled_time_to_interaction


def test_time_to_interaction_counts_only_right_interactions() -> None:
    s1, s4 = ScenarioStats(), ScenarioStats()
    s1.add(20, 5, "interacted", True, 4.0)
    s1.add(30, 2, "interacted", False, 9.0)  # interacted where it should not have: not counted
    s1.add(25, 3, "returned", False, 5.0)
    s4.add(5, 5, "interacted", True, 1.0)
    s4.add(6, 6, "interacted", True, 2.0)
    s4.add(1, 1, "watching", True, 0.2)
    assert s1.mean_time_to_interaction == pytest.approx(4.0)
    assert s4.mean_time_to_interaction == pytest.approx(1.5)
    assert ScenarioStats().mean_time_to_interaction is None
    assert s1.mean_robot_seconds == pytest.approx(6.0)
    evaluation = Evaluation("mujoco", "p", 0, 3, {1: s1, 4: s4})
    assert pooled_time_to_interaction(evaluation) == pytest.approx((4.0 + 1.0 + 2.0) / 3)
    assert evaluation.success_rate == pytest.approx(4 / 6)
