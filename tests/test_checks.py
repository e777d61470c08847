"""The one grammar of what a user writes: the number check, key paths, and the line of a key in a file."""

from __future__ import annotations

import numpy as np
import pytest

from pepper_mj.checks import SettingError, components, line_of, number

TEXT = """\
name = "a"                 # 1
floor = [[0, 0],           # 2
  [10, 0], [10, 8],        # 3: inside a value, not a table
  [0, 0]]                  # 4
[pepper]                   # 5
at = [4.0, 5.5]            # 6
[[scene]]                  # 7
name = "first"             # 8
[[scene.people]]           # 9
azimuth_deg = 0            # 10
[[scene.people]]           # 11
distance_m = 2             # 12
[scene.room]               # 13
rt60_s = 0.6               # 14
[[scene]]                  # 15
sensors.sound_noise_deg = 3   # 16
inline = { a = 1, b = 2 }  # 17
"quoted key" = 1           # 18
"""


@pytest.mark.parametrize("path, line, exact", [
    ("name", 1, True),
    ("floor", 2, True),
    ("floor[2]", 2, False),  # a value inside a list written over lines: the list's line
    ("pepper.at", 6, True),
    ("pepper.facing_deg", 5, False),  # not written: its table's header
    ("scene[0].name", 8, True),
    ("scene[0].people[0].azimuth_deg", 10, True),
    ("scene[0].people[1].distance_m", 12, True),
    ("scene[0].people[1].height_m", 11, False),
    ("scene[0].people", 9, False),  # the list itself: its first table
    ("scene[0].room.rt60_s", 14, True),
    ("scene[1].sensors.sound_noise_deg", 16, True),
    ("scene[1].inline.b", 17, False),  # inside an inline table: its line
    ("scene[1].quoted key", 18, True),
    ("scene[2].name", 1, False),  # no third scene: nothing holds it but the file
])
def test_the_line_of_a_key_is_found_through_tables_arrays_of_tables_and_dotted_keys(path: str, line: int,
                                                                                   exact: bool) -> None:
    assert line_of(TEXT, path) == (line, exact)


def test_a_key_path_has_names_and_indices() -> None:
    assert components("scene[0].people[12].waypoints[3][1]") == ["scene", 0, "people", 12, "waypoints", 3, 1]


@pytest.mark.parametrize("value, bounds, reason", [
    (True, {}, "must be a number, got True"),
    (np.bool_(True), {}, "must be a number"),
    ("3", {}, "must be a number, got '3'"),
    (float("nan"), {}, "must be finite, got nan"),
    (float("inf"), {"high": 5.0}, "must be finite"),
    (2.5, {"integer": True}, "must be an integer, got 2.5"),
    (10**400, {}, "must be a number of ordinary size, got a 401-digit integer"),
    (0.1, {"low": 0.3, "high": 20.0}, "must be within [0.3, 20], got 0.1"),
    (-1, {"low": 0.0}, "must be at least 0, got -1"),
    (0.0, {"above": 0.0}, "must be above 0, got 0.0"),
])
def test_the_number_check_refuses_with_the_reason_at_the_path(value, bounds: dict, reason: str) -> None:
    with pytest.raises(SettingError) as refused:
        number(value, "a.b[1]", **bounds)
    assert refused.value.path == "a.b[1]" and refused.value.reason.startswith(reason), refused.value
    assert str(refused.value).startswith(f"a.b[1]: {reason}")


def test_numpy_numbers_pass_and_bounds_as_large_as_a_seed_allow_large_integers() -> None:
    assert number(np.float32(2.0), "x", 0.0, 3.0) == 2.0 and number(np.int64(7), "x", integer=True) == 7
    assert number(2**62, "seed", 0, 2**63 - 1, integer=True) == 2**62
    assert number(1e30, "learning_rate", above=0.0) == 1e30  # a float that large is a float: bounds decide
