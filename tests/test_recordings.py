"""Recorded pedestrians read from the three published formats: positions in metres, velocities,
facings held while standing, statures, and one line for a bad file. Fixtures written here, values
computed by hand; the shared recordings, where present, are read whole."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from pepper_mj.hall.recordings import FORUM_MM_PER_PIXEL, RecordingError, read_recording
from pepper_mj.hall.visitors import ADULT_STATURE_M

SHARED = Path(__file__).resolve().parents[2] / "shared" / "datasets" / "pedestrians"


def _person(recording, person: int) -> dict[str, np.ndarray]:
    rows = recording.rows["id"] == person
    return {k: v[rows] for k, v in recording.rows.items()}


def test_obsmat_keeps_the_files_velocities_and_faces_the_walking_direction(tmp_path: Path) -> None:
    file = tmp_path / "obsmat.txt"
    # frame id x z y vx vz vy: person 1 walks along +y, then stands; person 2 stands, then walks along -x
    file.write_text("0 1 1.0 0 2.0 0.0 0 1.5\n6 1 1.0 0 2.6 0.0 0 1.5\n12 1 1.0 0 2.6 0.0 0 0.0\n"
                    "0 2 5.0 0 5.0 0.0 0 0.0\n6 2 4.4 0 5.0 -1.5 0 0.0\n")
    recording = read_recording(file, "obsmat", frames_per_s=15)
    assert (recording.people, recording.frames_per_s, recording.duration_s) == (2, 15, pytest.approx(12 / 15))
    one, two = _person(recording, 1), _person(recording, 2)
    assert one["y"].tolist() == [2.0, 2.6, 2.6] and one["vy"].tolist() == [1.5, 1.5, 0.0]
    assert one["facing_rad"] == pytest.approx([math.pi / 2] * 3), "held while standing"
    assert two["facing_rad"] == pytest.approx([math.pi, math.pi]), "before the first step: that step's way"
    assert all(ADULT_STATURE_M[0] <= s <= ADULT_STATURE_M[1] for s in recording.stature_m.values())


def test_trajnet_velocities_are_central_differences_over_time(tmp_path: Path) -> None:
    file = tmp_path / "trajnet.txt"
    file.write_text("10 7 0.0 0.0\n20 7 1.0 0.0\n30 7 3.0 0.0\n")  # 10 frames at 25 fps: 0.4 s
    person = _person(read_recording(file, "trajnet", frames_per_s=25), 7)
    assert person["time_s"] == pytest.approx([0.0, 0.4, 0.8])
    assert person["vx"] == pytest.approx([2.5, 3.75, 5.0]) and person["vy"] == pytest.approx([0, 0, 0])


def test_trajnets_tracklets_of_one_person_are_joined(tmp_path: Path) -> None:
    file = tmp_path / "trajnet.txt"
    # person 1 walks +x 0.5 m a frame; tracklet 2 begins the next frame where 1 was heading (x = 1.5), so
    # continues it; tracklet 3 begins that frame too, 2 m off, and tracklet 4 later: other people
    file.write_text("0 1 0.0 0.0\n10 1 0.5 0.0\n20 1 1.0 0.0\n30 2 1.5 0.0\n40 2 2.0 0.0\n"
                    "30 3 1.5 2.0\n40 3 1.5 2.5\n60 4 2.5 0.0\n70 4 3.0 0.0\n")
    recording = read_recording(file, "trajnet", frames_per_s=25)
    assert (recording.people, recording.joined) == (3, 1)
    one = _person(recording, 1)
    assert one["x"].tolist() == [0.0, 0.5, 1.0, 1.5, 2.0] and one["vx"] == pytest.approx([1.25] * 5)
    assert _person(recording, 3)["y"].tolist() == [2.0, 2.5] and _person(recording, 4)["x"].tolist() == [2.5, 3.0]


def test_the_forums_pixels_are_metres_at_its_scale_and_a_repeated_frame_keeps_the_first(tmp_path: Path) -> None:
    file = tmp_path / "tracks.txt"
    file.write_text("% Total number of trajectories in file are  1\n\nProperties.R1=[3 5 7 1.0 2.0];\n"
                    " TRACK.R1=[[100 200 5];[110 200 6];[999 999 6];[120 200 7]];\n")
    recording = read_recording(file, "edinburgh-forum")
    person = _person(recording, 1)
    metre = FORUM_MM_PER_PIXEL / 1000.0
    assert recording.frames_per_s == 9.0 and recording.repeated == 1
    assert person["x"] == pytest.approx([100 * metre, 110 * metre, 120 * metre])
    assert person["vx"] == pytest.approx([10 * metre * 9.0] * 3)


@pytest.mark.parametrize("text, fmt, said", [
    ("0 1 1.0 2.0\n0 2 x 2.0\n", "trajnet", ":2: not a number"),
    ("0 1 1.0 2.0\n\n0 2 1.0\n", "trajnet", ":3: 4 numbers expected, found 3"),
    ("0 1 1.0 0 2.0 nan 0 1\n", "obsmat", ":1: a number that is not finite"),
    ("0.5 1 1.0 2.0\n", "trajnet", ":1: frame and id must be whole numbers"),
    (" TRACK.R1=[[1 2 3];[4 5]];\n", "edinburgh-forum", ":1: 3 numbers expected, found 2"),
    ("TRACKS everywhere\n", "edinburgh-forum", ":1: not a TRACK.Rn"),
    ("", "trajnet", "holds nobody"),
])
def test_a_bad_recording_is_one_line_naming_the_file_and_line(text: str, fmt: str, said: str, tmp_path: Path) -> None:
    file = tmp_path / "bad.txt"
    file.write_text(text)
    with pytest.raises(RecordingError) as err:
        read_recording(file, fmt, frames_per_s=25)
    assert str(err.value).startswith(str(file)) and said in str(err.value) and "\n" not in str(err.value)


def test_a_format_without_its_frame_rate_or_an_unknown_one_is_refused(tmp_path: Path) -> None:
    file = tmp_path / "t.txt"
    file.write_text("0 1 1.0 2.0\n")
    with pytest.raises(RecordingError, match="needs its frames_per_s"):
        read_recording(file, "trajnet")
    with pytest.raises(RecordingError, match="unknown format 'csv'"):
        read_recording(file, "csv", frames_per_s=25)


def test_a_recording_is_pedpys_trajectory_data(tmp_path: Path) -> None:
    pedpy = pytest.importorskip("pedpy")
    file = tmp_path / "trajnet.txt"
    file.write_text("".join(f"{10 * f} 1 {0.48 * f} 0.0\n" for f in range(20)))  # 1.2 m/s along x
    data = read_recording(file, "trajnet", frames_per_s=25).trajectory_data()
    assert isinstance(data, pedpy.TrajectoryData) and data.frame_rate == 25 and len(data.data) == 20
    speed = pedpy.compute_individual_speed(traj_data=data, frame_step=10)
    assert speed["speed"].to_numpy() == pytest.approx(np.full(len(speed), 1.2))


@pytest.mark.skipif(not SHARED.is_dir(), reason="the shared recordings (../shared/datasets/pedestrians) are absent")
def test_the_shared_recordings_read_whole() -> None:
    forum = read_recording(SHARED / "edinburgh" / "tracks.01Jul.txt", "edinburgh-forum")
    assert forum.people == 1262 and 9.5 * 3600 < forum.duration_s < 10.5 * 3600
    eth = read_recording(SHARED / "eth" / "obsmat.txt", "obsmat", frames_per_s=15)
    walking = np.hypot(eth.rows["vx"], eth.rows["vy"])
    assert 1.3 < np.median(walking[walking >= 0.2]) < 1.7  # the README's 1.49 m/s, walking samples
