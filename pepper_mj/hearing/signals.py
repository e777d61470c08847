"""The sounds acoustic hearing simulates, as spectra of one audio buffer: speech, a bang, band noise,
diffuse noise.

A buffer's signals are built in the frequency domain, one rfft frame per
microphone: a stationary source through a room is its spectrum times the
room's transfer function at each bin (the buffer taken as one period). Levels
are sound pressure levels in dB re 20 uPa over the microphones' band (300 Hz -
8 kHz, Aldebaran's figure for NAO's microphones); for these broadband sounds
that is within a few dB of their A-weighted level, which is how rooms and
voices are quoted.
"""

from __future__ import annotations

import numpy as np

P_REF_PA = 20e-6
BAND_HZ = (300.0, 8000.0)


def pressure_pa(level_db: float) -> float:
    """RMS pressure of a level in dB SPL."""
    return P_REF_PA * 10.0 ** (level_db / 20.0)


def mean_square(spectra: np.ndarray, size: int) -> np.ndarray:
    """Mean square of the real signal(s) of ``size`` samples whose rfft is ``spectra`` (Parseval;
    the band holds neither DC nor Nyquist), along the last axis."""
    return 2.0 * np.sum(np.abs(spectra) ** 2, axis=-1) / size**2


def band_mask(size: int, fs: float) -> np.ndarray:
    f = np.fft.rfftfreq(size, 1.0 / fs)
    return (f >= BAND_HZ[0]) & (f <= BAND_HZ[1])


def _normalised(spectra: np.ndarray, size: int) -> np.ndarray:
    return spectra / np.sqrt(np.maximum(mean_square(spectra, size), 1e-30))[..., None]


def band_noise(rng: np.random.Generator, size: int, fs: float, shape: np.ndarray | None = None) -> np.ndarray:
    """The spectrum of Gaussian noise over the band (magnitude ``shape`` per bin, default flat), unit
    RMS: fans and motors."""
    bins = size // 2 + 1
    spectrum = (rng.standard_normal(bins) + 1j * rng.standard_normal(bins)) * band_mask(size, fs)
    if shape is not None:
        spectrum *= shape
    return _normalised(spectrum, size)


def speech_shape(size: int, fs: float) -> np.ndarray:
    """The long-term speech spectrum's magnitude: flat to 500 Hz, then falling 6 dB an octave."""
    f = np.fft.rfftfreq(size, 1.0 / fs)
    return 1.0 / np.maximum(f / 500.0, 1.0)


BANG_DECAY_S = 0.015
BANG_LENGTH_S = 0.06


def bang(rng: np.random.Generator, size: int, fs: float, at: int) -> np.ndarray:
    """The spectrum of a door bang at sample ``at``: a broadband burst decaying in 15 ms, unit RMS
    over its 60 ms (so its buffer's mean square is 60 ms / the buffer)."""
    length = min(int(BANG_LENGTH_S * fs), size - at)
    x = np.zeros(size)
    if length > 0:
        burst = np.fft.irfft(band_noise(rng, length, fs), length) * np.exp(-np.arange(length) / fs / BANG_DECAY_S)
        x[at:at + length] = burst / max(float(np.sqrt(np.mean(burst**2))), 1e-12)
    return np.fft.rfft(x) * band_mask(size, fs)


def diffuse_mixing(mics: np.ndarray, size: int, fs: float, speed_m_s: float) -> np.ndarray:
    """Per frequency bin, the factor that gives independent noises a diffuse field's coherence between
    the microphones, sin(k d)/(k d) (Cook et al. 1955): its Cholesky factor."""
    f = np.fft.rfftfreq(size, 1.0 / fs)
    d = np.linalg.norm(mics[:, None, :] - mics[None, :, :], axis=-1)
    coherence = np.sinc(2.0 * f[:, None, None] * d[None] / speed_m_s) + 1e-6 * np.eye(len(mics))
    return np.linalg.cholesky(coherence)


def diffuse_noise(rng: np.random.Generator, mixing: np.ndarray, size: int, fs: float) -> np.ndarray:
    """Spectra of band noise at every microphone with a diffuse field's coherence, unit RMS each;
    ``mixing`` from :func:`diffuse_mixing`."""
    bins, mics = mixing.shape[0], mixing.shape[1]
    white = (rng.standard_normal((bins, mics)) + 1j * rng.standard_normal((bins, mics))) * band_mask(size, fs)[:, None]
    return _normalised(np.einsum("fij,fj->if", mixing, white), size)
