"""What callers say under acoustic hearing, against truths it does not compute itself: IEC 61672's
A-weighting, a tone burst's level, and the robot's readings of speech and of its pauses."""

from __future__ import annotations

import math
from pathlib import Path

import mujoco
import numpy as np
import pytest

from pepper_mj.hearing import Room
from pepper_mj.hearing.voices import VoiceError, a_weighting, active_rms, read_wav
from pepper_mj.worlds.pepper_sim import PepperSim
from pepper_mj.worlds.sim_config import SimConfig


def _localizer(sim: PepperSim, room: Room, seed: int = 0):
    sim.localizer.reset(np.random.default_rng(seed), room=room)
    return sim.localizer


def test_a_weighting_is_iec_61672s_at_its_tabulated_frequencies() -> None:
    gains_db = 20.0 * np.log10(a_weighting(np.array([100.0, 1000.0, 4000.0, 10000.0])))
    assert gains_db == pytest.approx([-19.1, 0.0, 1.0, -2.5], abs=0.1)  # IEC 61672-1, table 3


def test_the_active_level_of_a_tone_burst_between_silences_is_the_bursts_rms() -> None:
    fs = 16000
    burst = 0.3 * np.sin(2 * np.pi * 1000.0 * np.arange(fs // 2) / fs)
    x = np.concatenate([np.zeros(fs // 2), burst, np.zeros(fs)])
    assert active_rms(x, fs) == pytest.approx(0.3 / math.sqrt(2.0), rel=0.02)


def test_a_wav_file_that_cannot_be_spoken_is_refused_in_one_line_naming_it(tmp_path) -> None:
    bad = tmp_path / "call.wav"
    bad.write_bytes(b"RIFF not really")
    with pytest.raises(VoiceError, match=r"call\.wav: not a WAV file") as refused:
        read_wav(bad, 16000.0)
    assert "\n" not in str(refused.value)


@pytest.fixture(scope="module")
def speaking() -> PepperSim:
    """Pepper hearing callers who say recorded and synthetic speech (the system packages')."""
    if not Path("/usr/share/pocketsphinx/test/data/librivox").is_dir():
        pytest.skip("Debian's pocketsphinx-testdata is not installed (scripts/system-packages.sh)")
    sim = PepperSim(SimConfig(hearing="acoustic"))
    mujoco.mj_forward(sim.model, sim.data)
    return sim


def test_callers_say_recorded_and_synthetic_speech_heard_in_its_words_and_not_in_its_pauses(speaking) -> None:
    localizer = _localizer(speaking, Room())
    stream, size = localizer.voices, localizer.size
    assert {name.split("/")[0] for name in stream.sources} >= {"librivox", "cards", "alsa", "espeak-ng", "flite"}
    lead = int(round(localizer.sound.period_s * localizer.fs))  # listen(0.0) hears the buffer before 0 s
    sounding = np.convolve(stream.samples != 0.0, np.ones(size), "valid")
    pause = int(np.flatnonzero(sounding == 0)[0])
    power = np.convolve(stream.samples**2, np.ones(size), "valid") / size
    words = np.flatnonzero(power >= 1.0)[::500][:12]  # buffers at least as loud as speech's active level
    assert len(words) == 12
    for k, start in enumerate(words):
        source = np.array([1.5 * math.cos(0.5 * k), 1.5 * math.sin(0.5 * k), 1.6])
        localizer.reset(np.random.default_rng(k))
        localizer.voice_at = int(start) + lead
        ears = speaking.ears(source)
        reading = localizer.listen(0.0, ears._replace(fan=None))  # the speech alone over the room's background
        centre = ears.mics.mean(axis=0)
        truth = math.degrees(math.atan2(source[1] - centre[1], source[0] - centre[0]))
        assert reading is not None and abs((reading.azimuth_deg - truth + 180.0) % 360.0 - 180.0) < 5.0
        localizer.voice_at = pause + lead
        assert localizer.listen(0.0, speaking.ears(source)) is None  # a pause: nothing above the floor


def test_a_scene_starts_when_its_caller_is_first_heard(speaking) -> None:
    """Where the buffer a call begins with holds nothing to report (here: the pause before an utterance),
    the scene's first reading is the first buffer of the call that rises above the floor, as the model
    hearing's first reading always is; a caller too quiet to hear in a second of speech is not heard."""
    localizer = _localizer(speaking, Room((12.0, 10.0, 3.0), rt60_s=0.6, noise_db=45.0))
    stream, step = localizer.voices, int(round(localizer.sound.period_s * localizer.fs))
    source = np.array([2.0, 1.0, 1.6])
    onset = int(stream.onsets[1])
    localizer.voice_at = onset - 3 * step + step  # the scene's first buffer three buffers before an utterance
    localizer.update(0.0, speaking.ears(source))
    assert localizer.readings == 1 and localizer.hold.world_bearing_deg() is not None
    assert (localizer.voice_at - (onset - 2 * step)) % step == 0 and localizer.voice_at > onset - 2 * step
    far = np.array([400.0, 0.0, 1.6])  # 400 m off in the free field: nothing rises above the floor
    localizer.reset(np.random.default_rng(1), room=Room(noise_db=45.0))
    localizer.update(0.0, speaking.ears(far))
    assert localizer.readings == 0 and localizer.hold.world_bearing_deg() is None
