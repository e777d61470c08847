"""Acoustic hearing: each audio buffer's four microphone signals simulated, and located as Pepper's
localiser would.

For every ~170 ms buffer (ALAudioDevice's 8192 samples at 48 kHz, here
processed at 16 kHz, which keeps the microphones' 8 kHz band; one rfft frame of
2744 samples) the signals hold: the active source at its 3-D position through the room
(:mod:`pepper_mj.hearing.room`), the room's diffuse background, the head fan
always and the neck or wheel motors while the head or the base moves. SRP-PHAT
(:mod:`pepper_mj.hearing.srp`) gives the direction in the head frame; the
buffer is reported, as ALSoundLocalization does, only when its energy rises
``sensitivity_db`` above the stationary floor (background and fan), with the
share of its energy the floor does not explain as ``energy``.

A buffer with no source sounding and no motor running holds the stationary
floor alone, whose level fluctuates by a fraction of a dB over 2700 samples,
never the several dB a report needs: such buffers are not simulated. The
stationary noises (the diffuse background, the fan fixed in the head) are drawn
from banks of realisations made once per localiser, and each robot noise
maker's path to the microphones is kept while its geometry stays within 0.5 mm.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cache

import numpy as np

from pepper_mj import pepper, settings
from pepper_mj.checks import SettingError
from pepper_mj.hearing import signals, voices
from pepper_mj.hearing.head import RigidSphere
from pepper_mj.hearing.room import SPEED_OF_SOUND_M_S, Room
from pepper_mj.hearing.srp import SrpPhat
from pepper_mj.observation import SoundHold, from_own_body
from pepper_mj.sensors import Capture, Ears, SoundModel

knob = settings.knob
SAMPLE_RATE_HZ = 16000.0
BUFFER_SAMPLES = 2744
"""One 170 ms buffer at 16 kHz, rounded to a size the FFT is quick at (2^3 7^3)."""
BANK = 64
"""Realisations of each stationary noise drawn from, at random, buffer by buffer."""


@dataclass(frozen=True)
class AcousticModel:
    """The levels and the threshold of acoustic hearing (dB SPL over the microphones' band).

    Pepper's documentation gives none of the robot's own noise levels: the fan and motor figures are
    assumptions of the order users measure on small robots (docs/hearing.md).
    """

    voice_db: tuple[float, float] = knob((60.0, 70.0), low=30.0, high=110.0, ordered=True)
    """A caller's active speech level at 1 m, A-weighted, drawn per scene: as people call (ANSI S3.5
    puts a normal voice at 60 dB, a raised one at 68)."""
    head: bool = True
    """The microphones on a rigid sphere of the head's size (:mod:`pepper_mj.hearing.head`); off: in free air."""
    speech: str = "recorded"
    """What a caller says: ``recorded``, speech that was spoken (:mod:`pepper_mj.hearing.voices`);
    ``speech-shaped``, stationary noise of speech's long-term spectrum (where a test needs a steady source)."""
    bang_db: float = knob(85.0, low=30.0, high=130.0)
    """A door bang's level at 1 m over its 60 ms."""
    fan_db: float = knob(45.0, low=0.0, high=90.0)
    """The head fan at the microphones, always on."""
    neck_motors_db: float = knob(55.0, low=0.0, high=90.0)
    """The HeadYaw and HeadPitch motors at the microphones while the head moves."""
    wheel_motors_db: float = knob(50.0, low=0.0, high=90.0)
    """The wheel motors at the microphones while the base turns."""
    mic_gain_sd_db: float = knob(1.0, low=0.0, high=10.0)
    """How far each microphone's sensitivity is off its nominal, drawn per robot (an assumption: capsules
    are sold to +-3 dB, and Pepper's are not documented)."""
    mic_phase_sd_deg: float = knob(3.0, low=0.0, high=90.0)
    """How far each microphone's phase is off over the band, drawn per robot (an assumption)."""
    self_noise_db: float = knob(30.0, low=0.0, high=90.0)
    """Each microphone's own noise, independent of the others' (an assumption: a capsule of 64 dB SNR)."""
    robot: int = knob(0, low=0)
    """Which robot: the seed its microphones' mismatch is drawn from."""
    sensitivity_db: float = knob(3.0, above=0.0, high=40.0)
    """A buffer is reported when its level rises this far above the stationary floor."""
    tail_s: float = knob(0.5, above=0.0, high=2.0)
    """How much of the reverberant tail is simulated (at RT60 1 s, 0.5 s leaves 0.1 % of its energy)."""

    def __post_init__(self) -> None:
        settings.check(self)
        if self.speech not in SPEECH:
            raise SettingError("AcousticModel.speech", f"must be one of {', '.join(SPEECH)}, got {self.speech!r}")


SPEECH = ("recorded", "speech-shaped")


@cache
def rigid_sphere(radius_m: float, fs: float, size: int) -> RigidSphere:
    return RigidSphere(radius_m, fs, size, SPEED_OF_SOUND_M_S)


def on_head(centre_weights: np.ndarray, mics: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The head's centre and each microphone's outward normal on it, wherever the head is."""
    centre = centre_weights @ mics
    return centre, (mics - centre) / np.linalg.norm(mics - centre, axis=1, keepdims=True)


def head_arrival(head: RigidSphere, mics: np.ndarray, centre_weights: np.ndarray):
    """When a plane wave from each direction reaches each microphone on ``head`` (the steering's model):
    at the centre, less each one's group advance over the speech band."""
    centre, normals = on_head(centre_weights, mics)
    return lambda units: -(units @ centre)[:, None] / SPEED_OF_SOUND_M_S - head.advance_s(units @ normals.T)


def sphere_through(mics: np.ndarray) -> tuple[np.ndarray, float]:
    """The sphere through four microphones: its centre as fixed weights of their positions (a
    rigid motion moves it with them) and its radius."""
    solution = np.linalg.solve(np.c_[-2.0 * mics, np.ones(len(mics))], -(mics**2).sum(axis=1))
    centre = solution[:3]
    weights = np.linalg.solve(np.r_[mics.T, np.ones((1, len(mics)))], np.r_[centre, 1.0])
    return weights, float(np.sqrt(centre @ centre - solution[3]))


class AcousticLocalizer:
    """The acoustic counterpart of :class:`pepper_mj.sensors.SoundLocalizer`: the same hold, captures
    and readings, from simulated microphone signals. ``head_mics`` are the microphones in the head
    frame (the array the localiser knows)."""

    def __init__(self, model: AcousticModel, sound: SoundModel, room: Room, head_mics: np.ndarray,
                 rng: np.random.Generator) -> None:
        self.model, self.sound, self.room = model, sound, room
        self.fs, self.size = SAMPLE_RATE_HZ, BUFFER_SAMPLES
        self._mixing = signals.diffuse_mixing(np.asarray(head_mics), self.size, self.fs, SPEED_OF_SOUND_M_S)
        self._omega = 2j * np.pi * np.fft.rfftfreq(self.size, 1.0 / self.fs)
        self._speech = signals.speech_shape(self.size, self.fs)
        self._band = signals.band_mask(self.size, self.fs)
        self._centre_weights, radius_m = sphere_through(np.asarray(head_mics))
        self.head = rigid_sphere(radius_m, self.fs, self.size) if model.head else None
        """The head that shapes the sound at each microphone (None: they are in free air)."""
        arrival = None if self.head is None else head_arrival(self.head, np.asarray(head_mics), self._centre_weights)
        self.srp = SrpPhat(head_mics, self.fs, self.size, SPEED_OF_SOUND_M_S, arrival)
        """Steered by the head's delays where there is one, as a localiser made for its robot is."""
        self.voices = voices.bundled_stream(self.fs) if model.speech == "recorded" else None
        """What callers say (None: speech-shaped noise)."""
        bank_rng = np.random.default_rng(0)
        self._diffuse = np.array([signals.diffuse_noise(bank_rng, self._mixing, self.size, self.fs)
                                  for _ in range(BANK)])
        self._noise = np.array([signals.band_noise(bank_rng, self.size, self.fs) for _ in range(BANK)])
        robot = np.random.default_rng([model.robot, 1])
        mics = len(head_mics)
        self.mismatch = (10.0 ** (robot.normal(0.0, model.mic_gain_sd_db, mics) / 20.0)
                         * np.exp(1j * np.radians(robot.normal(0.0, model.mic_phase_sd_deg, mics))))
        """This robot's microphones: each one's gain and phase off its nominal."""
        self._paths: dict[tuple, np.ndarray] = {}
        self._tail_mixing: dict[int, np.ndarray] = {}  # per tail length: rooms differ only in it
        self.hold = SoundHold()
        self.reset(rng)

    def reset(self, rng: np.random.Generator, sound: SoundModel | None = None, room: Room | None = None) -> None:
        """A new scene: a fresh hold, ``rng`` for every signal, the scene's sound model and room."""
        self.rng = rng
        self.sound = sound or self.sound
        self.room = room or self.room
        self.hold.clear()
        self.capture: Capture | None = None
        self.readings = 0
        self._next_capture_s = 0.0
        self._head_moved = self._base_moved = False
        self._tail: np.ndarray | None = None
        self._floor_key: tuple | None = None
        self._floor = np.zeros(0)
        self._images: dict[tuple, tuple[np.ndarray, np.ndarray]] = {}
        self._voice_db = float(rng.uniform(*self.model.voice_db))
        lead = int(round(self.sound.period_s * self.fs))  # a caller began one buffer before the scene
        self.voice_at = 0 if self.voices is None else int(rng.choice(self.voices.onsets)) + lead
        """Where in the speech stream this scene's caller is at the scene's start: one buffer into an
        utterance."""

    # -- the localiser's loop --------------------------------------------------------
    def due(self, time_s: float, head_moving: bool = False, base_moving: bool = False) -> bool:
        """Whether a buffer ends by ``time_s`` (the motors that ran meanwhile are remembered for it)."""
        self._head_moved |= head_moving
        self._base_moved |= base_moving
        return self._next_capture_s <= time_s

    def update(self, time_s: float, ears: Ears) -> None:
        """Locate every buffer that ended by ``time_s`` (the first ends at the scene's start: a caller
        began one buffer before it)."""
        self._head_moved |= ears.head_moving
        self._base_moved |= ears.base_moving
        while self._next_capture_s <= time_s:
            end = self._next_capture_s
            self._next_capture_s += self.sound.period_s
            reading = self.listen(end, ears, self._head_moved, self._base_moved)
            if reading is None and end <= 0.0:
                reading = self._first_heard(end, ears)
            self._head_moved, self._base_moved = ears.head_moving, ears.base_moving
            if reading is None:
                continue
            self.capture = reading
            self.readings += 1
            if not from_own_body(reading.elevation_deg):
                self.hold.add(end, pepper.wrap_deg(reading.azimuth_deg + ears.head_world_yaw_deg), ears.voice)

    def _first_heard(self, end_s: float, ears: Ears) -> Capture | None:
        """A scene starts when its caller is first heard, as the model hearing's first reading says: where
        the buffer their utterance begins with is too quiet to report (a soft first syllable, a far
        caller), the caller is taken on a buffer at a time, for up to a second of their speech."""
        if self.voices is None or not ears.voice or ears.source is None:
            return None
        step = int(round(self.sound.period_s * self.fs))
        for _ in range(int(1.0 / self.sound.period_s)):
            self.voice_at += step
            reading = self.listen(end_s, ears)
            if reading is not None:
                return reading
        return None

    def theta_bearing_deg(self, body_yaw_deg: float) -> float | None:
        return self.hold.body_bearing_deg(body_yaw_deg)

    # -- one buffer --------------------------------------------------------------------
    def listen(self, end_s: float, ears: Ears, head_moved: bool = False, base_moved: bool = False) -> Capture | None:
        """The reading of the buffer ending at ``end_s`` (None: nothing rose above the floor)."""
        spectra = self.spectra(end_s, ears, head_moved, base_moved)
        if spectra is None:
            return None
        m = self.model
        floor = sum(signals.pressure_pa(level) ** 2 for level in (self.room.noise_db, m.fan_db, m.self_noise_db))
        power = float(np.mean(signals.mean_square(spectra, self.size)))
        if 10.0 * np.log10(power / floor) < m.sensitivity_db:
            return None
        azimuth, elevation, confidence = self.srp.locate_spectra(spectra, self._floor_power(ears))
        return Capture(end_s, azimuth, elevation, confidence, 1.0 - floor / power, ears.head_world_yaw_deg)

    def spectra(self, end_s: float, ears: Ears, head_moved: bool = False,
                base_moved: bool = False) -> np.ndarray | None:
        """The four microphones' spectra for the buffer ending at ``end_s`` (None when only the
        stationary floor sounds, which never rises above itself)."""
        m = self.model
        start_s = end_s - self.sound.period_s
        sounding = ears.source is not None and (start_s < self.sound.speech_s if ears.voice else start_s < 0.0)
        motors = [(position, level) for position, level, on in
                  ((ears.neck_motors, m.neck_motors_db, head_moved), (ears.wheel_motors, m.wheel_motors_db, base_moved))
                  if on and position is not None]
        if not (sounding or motors):
            return None
        x = signals.pressure_pa(self.room.noise_db) * self._diffuse[self.rng.integers(BANK)]
        if sounding:
            x += self._source(ears, start_s)
        if ears.fan is not None:
            motors.append((ears.fan, m.fan_db))
        for position, level in motors:
            x += self._near(position, ears.mics, level)
        x = x * self.mismatch[:, None]
        return x + signals.pressure_pa(m.self_noise_db) * self._noise[self.rng.integers(BANK, size=len(x))]

    def _floor_power(self, ears: Ears) -> np.ndarray:
        """The stationary floor's power at each microphone and bin (the background, the fan and the
        microphones' own noise, through their mismatch), as a localiser that has listened to it alone
        estimates it: the mean over the banks' realisations. The fan and the microphones are on the
        same link, so it holds while the room does."""
        key = (self.room.noise_db, ears.fan is None)
        if self._floor_key != key:
            floor = signals.pressure_pa(self.room.noise_db) * self._diffuse  # realisations x mics x bins
            if ears.fan is not None:
                floor = floor + self._path(ears.fan, ears.mics, self.model.fan_db)[1][None] * self._noise[:, None, :]
            floor = floor * self.mismatch[:, None]
            own = signals.pressure_pa(self.model.self_noise_db) ** 2 * np.mean(np.abs(self._noise) ** 2, axis=0)
            self._floor_key, self._floor = key, np.mean(np.abs(floor) ** 2, axis=0) + own[None, :]
        return self._floor

    def _near(self, position: np.ndarray, mics: np.ndarray, level_db: float) -> np.ndarray:
        """Band noise from a point of the robot itself, by the direct path, at ``level_db`` at the
        microphones (their mean square)."""
        return self._path(position, mics, level_db)[1] * self._noise[self.rng.integers(BANK)]

    def _path(self, position: np.ndarray, mics: np.ndarray, level_db: float) -> tuple[tuple, np.ndarray]:
        """A noise maker's path to the microphones (kept while its geometry holds within 0.5 mm), and its key."""
        offsets = mics - position
        distances = np.sqrt((offsets * offsets).sum(axis=1))  # np.linalg.norm's arithmetic, quicker
        key = (level_db, *np.round(distances * 2000.0).astype(int).tolist())
        path = self._paths.get(key)
        if path is None:
            centre, normals = on_head(self._centre_weights, mics)
            reach = float(np.linalg.norm(position - centre))
            if self.head is not None and reach > self.head.radius_m:  # round the head (the motors below it)
                path = self.head.response(normals @ ((position - centre) / reach)) * np.exp(
                    -self._omega * reach / SPEED_OF_SOUND_M_S)[None, :]
            else:  # in free air (or inside the head, as its fan)
                path = (1.0 / distances)[:, None] * np.exp(
                    -self._omega[None, :] * (distances / SPEED_OF_SOUND_M_S)[:, None])
            path = signals.pressure_pa(level_db) * path / np.sqrt(np.mean(np.abs(path[:, self._band]) ** 2))
            if len(self._paths) > 512:
                self._paths.clear()
            self._paths[key] = path
        return key, path

    def _source(self, ears: Ears, start_s: float) -> np.ndarray:
        """The active source heard through the room: the direct sound and first reflections to each
        microphone, exact (on the head, or in free air), and the diffuse tail; scaled so that the direct
        sound at 1 m has the source's level."""
        images, reflection = self._image_sources(ears.source)
        transfer, nearest_m = self._early(ears, images, reflection)
        if not self.room.free_field:
            transfer = transfer + self._tail_transfer(nearest_m / SPEED_OF_SOUND_M_S * self.fs)
        if ears.voice and self.voices is not None:
            speech = self.voices.segment(self.voice_at + int(round(start_s * self.fs)), self.size)
            source, level = np.fft.rfft(speech) * self._band, self._voice_db
        elif ears.voice:
            source, level = signals.band_noise(self.rng, self.size, self.fs, self._speech), self._voice_db
        else:
            at = int(round((-self.sound.period_s / 2 - start_s) * self.fs))
            source, level = signals.bang(self.rng, self.size, self.fs, at), self.model.bang_db
        return signals.pressure_pa(level) * 4.0 * np.pi * transfer * source[None, :]

    def _early(self, ears: Ears, images: np.ndarray, reflection: np.ndarray) -> tuple[np.ndarray, float]:
        """The direct sound's and first reflections' transfer to each microphone (mics x bins), and the
        direct path's length to the nearest: each path a plane wave at the head (:mod:`head`), its
        delay and spreading to the head's centre, or, in free air, to each microphone."""
        if self.head is None:
            distances = np.linalg.norm(images[:, None, :] - ears.mics[None, :, :], axis=-1)  # paths x mics
            paths = np.exp(-self._omega[None, None, :] * (distances / SPEED_OF_SOUND_M_S)[..., None])
            gains = reflection[:, None] / (4.0 * np.pi * distances)
            return (gains[..., None] * paths).sum(axis=0), float(distances[0].min())
        centre, normals = on_head(self._centre_weights, ears.mics)
        offsets = images - centre
        distances = np.linalg.norm(offsets, axis=1)
        shaped = self.head.response((offsets / distances[:, None]) @ normals.T)  # paths x mics x bins
        delays = np.exp(-self._omega[None, :] * (distances / SPEED_OF_SOUND_M_S)[:, None])
        gains = reflection / (4.0 * np.pi * distances)
        return np.einsum("p,pf,pmf->mf", gains, delays, shaped), float(distances[0] - self.head.radius_m)

    def _image_sources(self, source: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        key = tuple(np.round(source, 3))
        if key not in self._images:
            if len(self._images) > 256:
                self._images.clear()
            self._images[key] = self.room.images(np.asarray(key))
        return self._images[key]

    def _tail_transfer(self, direct: float) -> np.ndarray:
        """The diffuse tail after the mean free path, folded onto one buffer, as a transfer (mics x bins):
        one realisation per scene
        (a room's response at a place is fixed, so its errors there are too), decaying at the RT60's
        rate, with a diffuse field's coherence between the microphones."""
        room = self.room
        if self._tail is None:
            length = int(min(self.model.tail_s, room.rt60_s) * self.fs)
            mixing = self._tail_mixing.get(length)
            if mixing is None:
                mixing = signals.diffuse_mixing(self.srp.mics, length, self.fs, SPEED_OF_SOUND_M_S)
                self._tail_mixing[length] = mixing
            noise = np.fft.irfft(signals.diffuse_noise(self.rng, mixing, length, self.fs), length, axis=1)
            decay = 13.8155 / room.rt60_s
            t = np.arange(length) / self.fs
            tail = noise * np.sqrt(room.tail_energy * decay / self.fs * np.exp(-decay * t))
            start = int(direct + room.mean_free_path_s * self.fs)
            at = (np.arange(tail.shape[0])[:, None] * self.size + (start + np.arange(length)) % self.size).ravel()
            folded = np.bincount(at, tail.ravel(), tail.shape[0] * self.size).reshape(tail.shape[0], self.size)
            self._tail = np.fft.rfft(folded, axis=1)
        return self._tail

