"""Acoustic hearing against truths it does not compute itself: geometry, pyroomacoustics' own signals and
rooms, the pinhole camera, and the protocol a real Pepper's readings arrive in."""

from __future__ import annotations

import json
import math
import subprocess
import sys

import mujoco
import numpy as np
import pyroomacoustics as pra
import pytest

from pepper_mj.hearing import AcousticLocalizer, AcousticModel, Room
from pepper_mj.hearing.head import RigidSphere
from pepper_mj.hearing.localizer import sphere_through
from pepper_mj.hearing.room import SPEED_OF_SOUND_M_S
from pepper_mj.hearing.srp import SrpPhat
from pepper_mj.naoqi.percepts import malformed_keys, own_body_sound, sound_bearing_deg, sound_located_value
from pepper_mj.observation import from_own_body
from pepper_mj.sensors import SoundModel, camera_angles, face_width_px
from pepper_mj.worlds.pepper_sim import MICROPHONES, PepperSim
from pepper_mj.worlds.sim_config import SimConfig

PEPPER_MJ = [sys.executable, "-m", "pepper_mj"]


@pytest.fixture(scope="module")
def sim() -> PepperSim:
    """Pepper at its home pose, hearing a steady caller in a raised voice through matched microphones (the
    array's geometry under test: every buffer sounds)."""
    ideal = AcousticModel(speech="speech-shaped", voice_db=(68.0, 68.0), mic_gain_sd_db=0.0, mic_phase_sd_deg=0.0)
    sim = PepperSim(SimConfig(hearing="acoustic", acoustic=ideal))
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


def test_the_rigid_sphere_is_transparent_when_small_doubles_the_pressure_facing_and_delays_as_kuhn_and_woodworth(
        ) -> None:
    """Duda & Martens' sphere against the classical limits: H -> 1 as ka -> 0; facing the wave at high
    frequency, pressure doubling (+6 dB); between two points at +-90 deg (ears) a plane wave from phi
    arrives 3 a sin(phi) / c apart at low frequency (Kuhn 1977) and a (phi + sin(phi)) / c at high
    (Woodworth's, group delay)."""
    a, c, fs, size = 0.09, SPEED_OF_SOUND_M_S, 16000.0, 2744
    sphere = RigidSphere(a, fs, size, c)
    f = np.fft.rfftfreq(size, 1.0 / fs)
    omega = 2.0 * np.pi * f
    low, high = np.argmin(np.abs(f - 60.0)), (f >= 4000.0) & (f <= 7000.0)
    assert np.abs(sphere.response(np.cos(np.radians(np.arange(0, 181, 15))))[:, low]) == pytest.approx(1.0, abs=0.01)
    assert 20.0 * np.log10(np.abs(sphere.response(np.array(1.0))[f >= 7000.0])) == pytest.approx(6.0, abs=0.5)
    for phi in (30.0, 60.0, 90.0):
        near, far = sphere.response(np.cos(np.radians(90.0 - phi))), sphere.response(np.cos(np.radians(90.0 + phi)))
        phase = np.unwrap(np.angle(near / far))  # numpy's convention: an earlier arrival leads in phase
        k = np.argmin(np.abs(f - 200.0))
        assert phase[k] / omega[k] == pytest.approx(3.0 * a * math.sin(math.radians(phi)) / c, rel=0.05)
        group = np.polyfit(omega[high], phase[high], 1)[0]
        assert group == pytest.approx(a * (math.radians(phi) + math.sin(math.radians(phi))) / c, rel=0.05)


def test_the_sphere_through_the_microphones_holds_all_four_and_moves_with_them() -> None:
    sim = PepperSim(SimConfig())
    mujoco.mj_forward(sim.model, sim.data)
    mics = sim.ears(None).mics
    weights, radius = sphere_through(mics)
    centre = weights @ mics
    assert np.linalg.norm(mics - centre, axis=1) == pytest.approx([radius] * 4, abs=1e-9)
    turn = np.array([[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]])
    moved = mics @ turn.T + np.array([1.0, 2.0, 0.5])
    assert weights @ moved == pytest.approx(turn @ centre + np.array([1.0, 2.0, 0.5]), abs=1e-12)


def test_each_robots_microphones_are_off_their_nominal_its_own_way() -> None:
    model = PepperSim(SimConfig()).model
    head_mics = model.site_pos[[model.site(name).id for name in MICROPHONES]]

    def mismatch(**keys) -> np.ndarray:
        return AcousticLocalizer(AcousticModel(speech="speech-shaped", **keys), SoundModel(), Room(), head_mics,
                                 np.random.default_rng(0)).mismatch
    assert mismatch(robot=3) == pytest.approx(mismatch(robot=3))
    assert not np.allclose(mismatch(robot=3), mismatch(robot=4))
    assert mismatch(mic_gain_sd_db=0.0, mic_phase_sd_deg=0.0) == pytest.approx(np.ones(4))
    drawn = np.concatenate([mismatch(robot=r) for r in range(100)])
    assert np.std(20.0 * np.log10(np.abs(drawn))) == pytest.approx(1.0, rel=0.15)
    assert np.std(np.degrees(np.angle(drawn))) == pytest.approx(3.0, rel=0.15)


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


def test_bins_a_stationary_interferer_fills_do_not_steer_once_its_floor_is_known() -> None:
    """Two microphones 0.1 m apart in pyroomacoustics' free field: a talker at 30 deg sounding only at
    1-2 kHz, a steady noise at 150 deg over the whole band. Plain PHAT weights every bin alike and
    follows the noise, which fills more bins; weighted by each bin's rise above the noise's own power
    (which pyroomacoustics' noise alone gives), the pair follows the talker."""
    fs, size, d = 16000, 4096, 0.1
    mics = np.array([[d / 2, 0.0, 0.0], [-d / 2, 0.0, 0.0]])
    srp = SrpPhat(mics, fs, size, SPEED_OF_SOUND_M_S)
    rng = np.random.default_rng(2)
    centre = np.array([50.0, 50.0, 1.5])
    f = np.fft.rfftfreq(8 * fs, 1.0 / fs)
    talk = np.fft.irfft(np.fft.rfft(rng.standard_normal(8 * fs)) * ((f >= 1000) & (f <= 2000)), 8 * fs)

    def heard(theta: float, signal: np.ndarray) -> np.ndarray:
        room = pra.AnechoicRoom(dim=3, fs=fs, sigma2_awgn=1e-12)
        a = math.radians(theta)
        room.add_source(centre + 40.0 * np.array([math.cos(a), math.sin(a), 0.0]), signal=signal)
        room.add_microphone_array((mics + centre).T)
        room.simulate()
        return room.mic_array.signals[:, 4000:4000 + 16 * size]

    noise = heard(150.0, 0.3 * rng.standard_normal(8 * fs))
    both = heard(30.0, talk)[:, :noise.shape[1]] + noise
    frames = lambda x: np.fft.rfft(x.reshape(2, -1, size), axis=2)  # noqa: E731
    floor = np.mean(np.abs(frames(noise)) ** 2, axis=1)
    spectra = frames(both)[:, 0]
    expected = {theta: -d * math.cos(math.radians(theta)) / SPEED_OF_SOUND_M_S for theta in (30.0, 150.0)}
    plain = srp._lags[int(np.argmax(srp.correlations(spectra)[0]))]
    weighted = srp._lags[int(np.argmax(srp.correlations(spectra, floor)[0]))]
    assert plain == pytest.approx(expected[150.0], abs=2e-5)
    assert weighted == pytest.approx(expected[30.0], abs=2e-5)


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
    # errs as the room does: neither exact nor the model's 10 deg Gaussian (whose median |error| is 6.7 deg);
    # the median, not the spread, since the room's table has the tails of readings that flip
    assert 0.0 < np.median(np.abs(errors)) < 4.0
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


def test_the_hearing_report_tabulates_each_bin_and_summarises_front_and_back(tmp_path) -> None:
    out = tmp_path / "json"
    done = subprocess.run([*PEPPER_MJ, "hearing", "--room", "size_m = [12, 10, 3], rt60_s = 0.6, noise_db = 45",
                           "--callers", "2", "--json", str(out), "--out", str(tmp_path / "plots"), "--no-progress"],
                          capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    result = json.loads(out.read_text())
    bins = result["bins"]
    assert [b["from_deg"] for b in bins] == list(range(-180, 180, 30))
    assert all(b["buffers"] == 2 * result["buffers_per_call"] for b in bins)
    s = result["summary"]
    assert set(s) == {"mean_error_front_deg", "mean_error_back_deg", "front_back_confusions", "dropouts", "sources"}
    readings = sum(b["readings"] for b in bins)
    assert s["dropouts"] == pytest.approx(1.0 - readings / sum(b["buffers"] for b in bins))
    front = [b for b in bins if -120 <= b["from_deg"] and b["to_deg"] <= 120 and b["readings"]]
    assert s["mean_error_front_deg"] == pytest.approx(
        sum(b["mean_error_deg"] * b["readings"] for b in front) / sum(b["readings"] for b in front))
    assert any(name.startswith("librivox/") for name in s["sources"])
    assert {p.name for p in (tmp_path / "plots").iterdir()} - {".lock"} == {"error_by_bearing.png", "rates.png"}


@pytest.mark.parametrize("args, message", [
    (["--room", "size_m = [2, 2, 3], rt60_s = 0.6"], "--room: holds no caller 1-4 m away"),
    (["--room", "rt60_s = 0.6"], "the free field does not reverberate"),
    (["--room", "noise_db = 45", "--callers", "0"], "--callers: expected a positive integer"),
])
def test_a_bad_hearing_report_is_one_line_and_writes_nothing(tmp_path, args: list, message: str) -> None:
    out = tmp_path / "h.json"
    done = subprocess.run([*PEPPER_MJ, "hearing", *args, "--json", str(out), "--no-progress"], capture_output=True,
                          text=True, timeout=300)
    last = done.stderr.strip().splitlines()[-1]  # argparse's usage may stand above it
    assert done.returncode == 2 and message in last and last.startswith("pepper-mj"), done.stderr
    assert "Traceback" not in done.stderr and not out.exists()
