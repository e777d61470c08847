"""Acoustic hearing against truths it does not compute itself: geometry, pyroomacoustics' own signals and
rooms, the pinhole camera, and the protocol a real Pepper's readings arrive in."""

from __future__ import annotations

import math
import subprocess
import sys

import mujoco
import numpy as np
import pyroomacoustics as pra
import pytest

from pepper_mj.hearing import AcousticLocalizer, Room
from pepper_mj.hearing.room import SPEED_OF_SOUND_M_S
from pepper_mj.hearing.srp import SrpPhat
from pepper_mj.naoqi.percepts import malformed_keys, own_body_sound, sound_bearing_deg, sound_located_value
from pepper_mj.observation import from_own_body
from pepper_mj.sensors import camera_angles, face_width_px
from pepper_mj.worlds.pepper_sim import PepperSim
from pepper_mj.worlds.sim_config import SimConfig

PEPPER_MJ = [sys.executable, "-m", "pepper_mj"]


@pytest.fixture(scope="module")
def sim() -> PepperSim:
    """Pepper at its home pose, hearing through its microphones."""
    sim = PepperSim(SimConfig(hearing="acoustic"))
    mujoco.mj_forward(sim.model, sim.data)
    return sim


def _localizer(sim: PepperSim, room: Room, seed: int = 0) -> AcousticLocalizer:
    sim.localizer.reset(np.random.default_rng(seed), room=room)
    return sim.localizer


def _bearing_error_deg(sim: PepperSim, localizer: AcousticLocalizer, azimuth: float, distance: float,
                       seed: int) -> float:
    """The error of the first reading of a caller (a scene of its own, drawn with ``seed``)."""
    source = np.array([distance * math.cos(math.radians(azimuth)), distance * math.sin(math.radians(azimuth)), 1.6])
    localizer.reset(np.random.default_rng(seed))
    ears = sim.ears(source)
    reading = localizer.listen(0.0, ears)
    assert reading is not None, (azimuth, distance)
    centre = ears.mics.mean(axis=0)
    truth = math.degrees(math.atan2(source[1] - centre[1], source[0] - centre[0]))
    return abs((reading.azimuth_deg - truth + 180.0) % 360.0 - 180.0)


def test_an_anechoic_source_is_located_within_5_degrees_of_its_bearing_all_around(sim: PepperSim) -> None:
    localizer = _localizer(sim, Room())
    errors = [_bearing_error_deg(sim, localizer, azimuth, distance, seed=i)
              for i, (azimuth, distance) in enumerate((a, d) for a in range(-180, 180, 10) for d in (1.0, 2.0, 4.0))]
    assert max(errors) < 5.0, max(errors)


def test_a_microphone_pairs_time_difference_is_d_cos_theta_over_c() -> None:
    """Two microphones 0.1 m apart in pyroomacoustics' free field, a far source at theta: the pair's
    GCC-PHAT peaks at d cos(theta) / c."""
    fs, d = 16000, 0.1
    mics = np.array([[d / 2, 0.0, 0.0], [-d / 2, 0.0, 0.0]])
    srp = SrpPhat(mics, fs, 4096, SPEED_OF_SOUND_M_S)
    rng = np.random.default_rng(1)
    for theta in (0.0, 30.0, 60.0, 90.0, 120.0, 150.0, 180.0):
        room = pra.AnechoicRoom(dim=3, fs=fs, sigma2_awgn=1e-8)
        centre = np.array([50.0, 50.0, 1.5])
        room.add_source(centre + 40.0 * np.array([math.cos(math.radians(theta)), math.sin(math.radians(theta)), 0.0]),
                        signal=rng.standard_normal(fs))
        room.add_microphone_array((mics + centre).T)
        room.simulate()
        signals = room.mic_array.signals[:, 4000:8096]
        gcc = srp.correlations(np.fft.rfft(signals, 4096, axis=1))[0]
        lag_s = srp._lags[int(np.argmax(gcc))]
        # mic 0 (at +x) hears a source at theta earlier by d cos(theta) / c
        assert lag_s == pytest.approx(-d * math.cos(math.radians(theta)) / SPEED_OF_SOUND_M_S, abs=2e-5), theta


def test_the_rooms_sabine_absorption_is_pyroomacoustics_and_its_reverberant_energy_matches_a_full_image_model() -> None:
    """The early reflections plus the statistical tail carry the reverberant energy that a full
    image-source model (pyroomacoustics at the order its RT60 needs) puts there, within 2 dB."""
    room = Room((6.0, 5.0, 3.0), rt60_s=0.5)
    absorption, order = pra.inverse_sabine(0.5, [6.0, 5.0, 3.0])
    assert room.absorption == pytest.approx(absorption, rel=1e-6)
    source, mic = np.array([1.5, 0.5, 1.6]), np.array([0.0, 0.0, 1.2])
    full = pra.ShoeBox([6.0, 5.0, 3.0], fs=16000, materials=pra.Material(absorption), max_order=order)
    full.add_source(source + room.origin)
    full.add_microphone((mic + room.origin)[:, None])
    full.compute_rir()
    rir = np.asarray(full.rir[0][0])
    peak = int(np.argmax(np.abs(rir)))  # the direct sound (pyroomacoustics delays it by its filter's half length)
    direct_full, reverberant_full = float(np.sum(rir[:peak + 40] ** 2)), float(np.sum(rir[peak + 40:] ** 2))
    images, reflection = room.images(source)
    distances = np.linalg.norm(images - mic, axis=1)
    first = [(r / (4 * math.pi * d)) ** 2 for r, d in zip(reflection, distances, strict=True) if d > distances.min()]
    ours = sum(first) + room.tail_energy
    direct_ours = (1 / (4 * math.pi * distances.min())) ** 2
    assert 10 * math.log10((ours / direct_ours) / (reverberant_full / direct_full)) == pytest.approx(0.0, abs=2.0)


def test_the_bearing_error_grows_with_the_reverberation_time(sim: PepperSim) -> None:
    places = [(a, d) for a in range(-180, 180, 20) for d in (2.0, 3.0)]
    means = []
    localizer = _localizer(sim, Room(noise_db=45.0))
    anechoic = np.mean([_bearing_error_deg(sim, localizer, a, d, seed=i) for i, (a, d) in enumerate(places)])
    for rt60 in (0.3, 0.6, 1.0):
        localizer.room = Room((12.0, 10.0, 3.0), rt60_s=rt60, noise_db=45.0)
        means.append(np.mean([_bearing_error_deg(sim, localizer, a, d, seed=i) for i, (a, d) in enumerate(places)]))
    assert anechoic < means[0] < means[1] < means[2], (anechoic, means)


def test_the_robots_own_motors_make_readings_from_below_its_head_which_the_state_never_holds(sim: PepperSim) -> None:
    localizer = _localizer(sim, Room((12.0, 10.0, 3.0), rt60_s=0.6, noise_db=45.0))
    for k in range(6):  # no source at all: the neck motors run
        localizer.update(k * localizer.sound.period_s, sim.ears(None, head_moving=True))
    assert localizer.readings == 6
    reading = localizer.capture
    assert from_own_body(reading.elevation_deg), reading
    assert localizer.hold.world_bearing_deg() is None  # discarded by the loop, as on the robot
    served = sound_located_value([0, 0], reading.azimuth_deg, [0.0] * 6, reading.elevation_deg)
    assert own_body_sound(served)  # and the robot bridge discards what a Pepper would serve,
    assert sound_bearing_deg(served) is not None and not malformed_keys({"ALSoundLocalization/SoundLocated": served})
    level = sound_located_value([0, 0], 30.0, [0.0] * 6, -20.0)  # a valid reading, not a fault
    assert not own_body_sound(level)
    quiet = _localizer(sim, Room((12.0, 10.0, 3.0), rt60_s=0.6, noise_db=45.0))
    for k in range(6):
        quiet.update(k * quiet.sound.period_s, sim.ears(None))
    assert quiet.readings == 0  # fans and the room's noise alone never rise above their own floor


def test_a_faces_pixel_width_at_distance_d_is_the_pinhole_projection(sim: PepperSim) -> None:
    camera = sim.model.camera("CameraTop").id
    pos, mat = sim.data.cam_xpos[camera], sim.data.cam_xmat[camera]
    forward, left = -mat.reshape(3, 3)[:, 2], -mat.reshape(3, 3)[:, 0]
    for depth in (0.5, 1.0, 2.0, 4.0):
        edges = [camera_angles(pos + depth * forward + s * 0.075 * left, pos, mat)[0] for s in (1, -1)]
        # the image's 320 pixels span the horizontal field of view on the image plane (tan)
        hfov = math.radians(56.3)
        pixels = (math.tan(math.radians(edges[0])) - math.tan(math.radians(edges[1]))) / (2 * math.tan(hfov / 2)) * 320
        assert face_width_px(depth, 0.15, 320, 56.3) == pytest.approx(pixels, rel=1e-6)


@pytest.mark.parametrize("keys, message", [
    (["rt60_s = -0.6"], "scene[0].room.rt60_s: must be within [0, 3]"),
    (["rt60_s = 0.5", "size_m = [3, 3, 3]"], "does not hold person 0"),
])
def test_a_bad_room_in_a_scene_file_is_one_line_naming_file_line_and_key(tmp_path, keys: list, message: str) -> None:
    scene = tmp_path / "room.toml"
    scene.write_text("[[scene]]\nname = \"caller\"\n\n[[scene.people]]\nazimuth_deg = 120\ndistance_m = 2.5\n"
                     "speaking = true\n\n[scene.room]\n" + "\n".join(keys) + "\n")
    done = subprocess.run([*PEPPER_MJ, "evaluate", "--policy", "builtin:scripted", "--world", "mujoco", "--hearing",
                           "acoustic", "--scenes", str(scene), "--episodes-per-scenario", "1"],
                          capture_output=True, text=True, timeout=120)
    assert done.returncode == 2 and done.stderr.count("\n") == 1, done.stderr
    line = 10 + next(i for i, k in enumerate(keys) if k.split(" =")[0] in done.stderr)
    assert f"{scene}:{line}:" in done.stderr and message in done.stderr, done.stderr


def test_an_unknown_hearing_or_acoustic_hearing_in_the_panorama_is_refused_before_any_work() -> None:
    done = subprocess.run([*PEPPER_MJ, "evaluate", "--policy", "builtin:scripted", "--hearing", "ears"],
                          capture_output=True, text=True, timeout=60)
    assert done.returncode == 2 and "invalid choice: 'ears'" in done.stderr.splitlines()[-1]
    done = subprocess.run([*PEPPER_MJ, "evaluate", "--policy", "builtin:scripted", "--hearing", "acoustic"],
                          capture_output=True, text=True, timeout=60)
    assert done.returncode == 2 and done.stderr.count("\n") == 1 and "only the MuJoCo world" in done.stderr


def test_the_panorama_draws_held_errors_from_the_acoustic_calibration_table() -> None:
    """Each bin's draws reproduce the table's quantiles (the table is what the 3-D world's microphones
    gave, scripts/calibrate_hearing.py); an unknown room or a mix with the Gaussian error is refused."""
    from pepper_mj.hearing.calibration import azimuth_bin, draw_error_deg, table
    from pepper_mj.worlds.panorama import PanoramaConfig

    rng = np.random.default_rng(3)
    for azimuth in (-165.0, -45.0, 15.0, 135.0):
        quantiles = table()["rooms"]["rt60-0.6"]["quantiles_deg"][azimuth_bin(azimuth)]
        draws = [draw_error_deg("rt60-0.6", azimuth, rng) for _ in range(4000)]
        assert np.quantile(draws, [0.25, 0.5, 0.75]) == pytest.approx([quantiles[5], quantiles[10], quantiles[15]],
                                                                      abs=0.3)
    assert "provenance" in table() and table()["provenance"]["command"].startswith("python scripts/calibrate_hearing")
    from pepper_mj.worlds.panorama import PanoramaEnv

    env = PanoramaEnv(PanoramaConfig(sound_error_table="rt60-0.6"))
    errors = []
    for seed in range(200):
        env.reset(seed=seed, options={"scenario": 1})
        errors.append((env._sound_azimuth - env.scene.sound_azimuth_deg + 180.0) % 360.0 - 180.0)
    assert 0.0 < np.std(errors) < 5.0  # errs as the room does: neither exact nor the model's 10 deg
    with pytest.raises(ValueError, match="unknown sound error table 'loud'"):
        PanoramaConfig(sound_error_table="loud")
    with pytest.raises(ValueError, match="leave sound_noise_deg"):
        PanoramaConfig(sound_error_table="rt60-0.6", sound_noise_deg=10.0)


def test_a_world_room_that_does_not_hold_a_scene_files_people_is_refused_before_any_work() -> None:
    done = subprocess.run([*PEPPER_MJ, "evaluate", "--policy", "builtin:scripted", "--world", "mujoco", "--hearing",
                           "acoustic", "--room", "size_m = [8, 6, 3], rt60_s = 0.5", "--scenes", "lobby"],
                          capture_output=True, text=True, timeout=60)
    assert done.returncode == 2 and done.stderr.count("\n") == 1, done.stderr
    assert "the 8 x 6 x 3 m room does not hold family 'door-bangs'" in done.stderr
    done = subprocess.run([*PEPPER_MJ, "evaluate", "--policy", "builtin:scripted", "--room", "noise_db = 50"],
                          capture_output=True, text=True, timeout=60)
    assert done.returncode == 2 and "give --hearing acoustic too" in done.stderr
