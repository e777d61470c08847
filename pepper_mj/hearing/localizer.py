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

import numpy as np

from pepper_mj import pepper, settings
from pepper_mj.hearing import signals
from pepper_mj.hearing.room import SPEED_OF_SOUND_M_S, Room
from pepper_mj.hearing.srp import SrpPhat
from pepper_mj.observation import SoundHold, from_own_body
from pepper_mj.sensors import Capture, Ears, SoundModel

knob = settings.knob
SAMPLE_RATE_HZ = 16000.0
TAPS = 32  # windowed-sinc fractional delay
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

    voice_db: float = knob(68.0, low=30.0, high=110.0)
    """A caller's level at 1 m: a raised voice (ANSI S3.5: 68.3 dB)."""
    bang_db: float = knob(85.0, low=30.0, high=130.0)
    """A door bang's level at 1 m over its 60 ms."""
    fan_db: float = knob(45.0, low=0.0, high=90.0)
    """The head fan at the microphones, always on."""
    neck_motors_db: float = knob(55.0, low=0.0, high=90.0)
    """The HeadYaw and HeadPitch motors at the microphones while the head moves."""
    wheel_motors_db: float = knob(50.0, low=0.0, high=90.0)
    """The wheel motors at the microphones while the base turns."""
    sensitivity_db: float = knob(3.0, above=0.0, high=40.0)
    """A buffer is reported when its level rises this far above the stationary floor."""
    tail_s: float = knob(0.5, above=0.0, high=2.0)
    """How much of the reverberant tail is simulated (at RT60 1 s, 0.5 s leaves 0.1 % of its energy)."""

    def __post_init__(self) -> None:
        settings.check(self)


class AcousticLocalizer:
    """The acoustic counterpart of :class:`pepper_mj.sensors.SoundLocalizer`: the same hold, captures
    and readings, from simulated microphone signals. ``head_mics`` are the microphones in the head
    frame (the array the localiser knows)."""

    def __init__(self, model: AcousticModel, sound: SoundModel, room: Room, head_mics: np.ndarray,
                 rng: np.random.Generator) -> None:
        self.model, self.sound, self.room = model, sound, room
        self.fs, self.size = SAMPLE_RATE_HZ, BUFFER_SAMPLES
        self.srp = SrpPhat(head_mics, self.fs, self.size, SPEED_OF_SOUND_M_S)
        self._mixing = signals.diffuse_mixing(np.asarray(head_mics), self.size, self.fs, SPEED_OF_SOUND_M_S)
        self._omega = 2j * np.pi * np.fft.rfftfreq(self.size, 1.0 / self.fs)
        self._speech = signals.speech_shape(self.size, self.fs)
        bank_rng = np.random.default_rng(0)
        self._diffuse = np.array([signals.diffuse_noise(bank_rng, self._mixing, self.size, self.fs)
                                  for _ in range(BANK)])
        self._noise = np.array([signals.band_noise(bank_rng, self.size, self.fs) for _ in range(BANK)])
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
        self._images: dict[tuple, tuple[np.ndarray, np.ndarray]] = {}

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
            self._head_moved, self._base_moved = ears.head_moving, ears.base_moving
            if reading is None:
                continue
            self.capture = reading
            self.readings += 1
            if not from_own_body(reading.elevation_deg):
                self.hold.add(end, pepper.wrap_deg(reading.azimuth_deg + ears.head_world_yaw_deg), ears.voice)

    def theta_bearing_deg(self, body_yaw_deg: float) -> float | None:
        return self.hold.body_bearing_deg(body_yaw_deg)

    # -- one buffer --------------------------------------------------------------------
    def listen(self, end_s: float, ears: Ears, head_moved: bool = False, base_moved: bool = False) -> Capture | None:
        """The reading of the buffer ending at ``end_s`` (None: nothing rose above the floor)."""
        spectra = self.spectra(end_s, ears, head_moved, base_moved)
        if spectra is None:
            return None
        m = self.model
        floor = signals.pressure_pa(self.room.noise_db) ** 2 + signals.pressure_pa(m.fan_db) ** 2
        power = float(np.mean(signals.mean_square(spectra, self.size)))
        if 10.0 * np.log10(power / floor) < m.sensitivity_db:
            return None
        azimuth, elevation, confidence = self.srp.locate_spectra(spectra)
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
        return x

    def _near(self, position: np.ndarray, mics: np.ndarray, level_db: float) -> np.ndarray:
        """Band noise from a point of the robot itself, by the direct path, at ``level_db`` at the
        microphones (their mean square)."""
        offsets = mics - position
        distances = np.sqrt((offsets * offsets).sum(axis=1))  # np.linalg.norm's arithmetic, quicker
        key = (level_db, *np.round(distances * 2000.0).astype(int).tolist())
        path = self._paths.get(key)
        if path is None:
            gains = (1.0 / distances) / np.sqrt(np.mean(1.0 / distances**2))
            path = gains[:, None] * np.exp(-self._omega[None, :] * (distances / SPEED_OF_SOUND_M_S)[:, None])
            path = signals.pressure_pa(level_db) * path
            if len(self._paths) > 512:
                self._paths.clear()
            self._paths[key] = path
        return path * self._noise[self.rng.integers(BANK)]

    def _source(self, ears: Ears, start_s: float) -> np.ndarray:
        """The active source heard through the room: the direct sound and first reflections to each
        microphone, exact, and the diffuse tail; scaled so that the direct sound at 1 m has the source's
        level."""
        images, reflection = self._image_sources(ears.source)
        distances = np.linalg.norm(images[:, None, :] - ears.mics[None, :, :], axis=-1)  # images x mics
        delays = distances / SPEED_OF_SOUND_M_S * self.fs
        response = _responses(delays, reflection[:, None] / (4.0 * np.pi * distances), self.size)
        if not self.room.free_field:
            response = response + self._tail_response(float(delays.min()))
        transfer = np.fft.rfft(response, axis=1)
        if ears.voice:
            source, level = signals.band_noise(self.rng, self.size, self.fs, self._speech), self.model.voice_db
        else:
            at = int(round((-self.sound.period_s / 2 - start_s) * self.fs))
            source, level = signals.bang(self.rng, self.size, self.fs, at), self.model.bang_db
        return signals.pressure_pa(level) * 4.0 * np.pi * transfer * source[None, :]

    def _image_sources(self, source: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        key = tuple(np.round(source, 3))
        if key not in self._images:
            if len(self._images) > 256:
                self._images.clear()
            self._images[key] = self.room.images(np.asarray(key))
        return self._images[key]

    def _tail_response(self, direct: float) -> np.ndarray:
        """The diffuse tail after the mean free path, folded onto one buffer: one realisation per scene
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
            self._tail = np.bincount(at, tail.ravel(), tail.shape[0] * self.size).reshape(tail.shape[0], self.size)
        return self._tail


def _responses(delays: np.ndarray, gains: np.ndarray, size: int) -> np.ndarray:
    """Impulse responses (one per microphone, folded onto ``size`` samples) summing, per path, a
    windowed-sinc impulse of ``gains`` at fractional ``delays`` (samples; arrays of paths x microphones)."""
    mics = delays.shape[1]
    base = np.floor(delays).astype(int) - TAPS // 2 + 1
    taps = base[..., None] + np.arange(TAPS)
    offsets = taps - delays[..., None]
    kernel = np.sinc(offsets) * (0.5 + 0.5 * np.cos(np.pi * offsets / (TAPS / 2)))
    flat = (np.arange(mics)[None, :, None] * size + taps % size).ravel()
    return np.bincount(flat, (gains[..., None] * kernel).ravel(), mics * size).reshape(mics, size)
