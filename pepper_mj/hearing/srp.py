"""Where a sound comes from, from four microphone signals: SRP-PHAT over a grid of directions.

The steered response power with the phase transform (DiBiase, Silverman and
Brandstein 2001) sums, over the six microphone pairs, each pair's GCC-PHAT at
the time difference a direction would give. It is what robots with small
arrays use (ODAS, ManyEars): the phase transform keeps the direct sound's
timing and discounts the room's colouring. In a reverberant room or at a low
signal-to-noise ratio a reflection or the mirror direction can win, so
confusions stay, as on Pepper.

The grid is in the head frame, so its time differences are computed once. Only
time differences the array can produce matter (under 0.4 ms), so each pair's
PHAT-weighted cross-spectrum is averaged over bands of 8 bins (the
correlation windowed to +-16 ms, as Welch's method does) and its correlation
evaluated at those lags alone. A coarse search (4 deg x 10 deg) is refined at
1 deg x 2.5 deg around its best direction.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Callable

import numpy as np

from pepper_mj import pepper
from pepper_mj.hearing.signals import BAND_HZ

SMOOTHING_BINS = 8
LAG_STEP_S = 1.0 / 128000.0
COARSE = (4.0, 10.0)
FINE = (1.0, 2.5)
ELEVATION_LIMIT_DEG = 85.0


def _unit(azimuth_deg: np.ndarray, elevation_deg: np.ndarray) -> np.ndarray:
    az, el = np.radians(azimuth_deg), np.radians(elevation_deg)
    return np.stack([np.cos(el) * np.cos(az), np.cos(el) * np.sin(az), np.sin(el)], -1)


class SrpPhat:
    """SRP-PHAT for one rigid array (``mics``: positions in the head frame, one per row) on spectra of
    ``size``-sample frames at ``fs``."""

    def __init__(self, mics: np.ndarray, fs: float, size: int, speed_m_s: float,
                 arrival: Callable[[np.ndarray], np.ndarray] | None = None) -> None:
        self.mics = np.asarray(mics, dtype=float)
        self.fs, self.size, self.speed = fs, size, speed_m_s
        self.arrival = arrival or (lambda units: -(units @ self.mics.T) / speed_m_s)
        """When a plane wave from each direction (unit vectors) reaches each microphone, relative to the
        array's origin (s; free field by default; a head's, :mod:`pepper_mj.hearing.head`)."""
        self.pairs = np.array(list(itertools.combinations(range(len(self.mics)), 2)))
        f = np.fft.rfftfreq(size, 1.0 / fs)
        band = np.flatnonzero((f >= BAND_HZ[0]) & (f <= BAND_HZ[1]))
        self._band = slice(band[0], band[0] + len(band) // SMOOTHING_BINS * SMOOTHING_BINS)  # bins in a row
        centres = f[self._band].reshape(-1, SMOOTHING_BINS).mean(axis=1)
        az, el = np.meshgrid(np.arange(-180.0, 180.0, 1.0), np.arange(-90.0, 90.1, 1.0), indexing="ij")
        reach = np.abs(self._pair_lags(np.stack([az.ravel(), el.ravel()], 1))).max()
        self._lags = np.arange(-math.ceil(reach / LAG_STEP_S) - 2, math.ceil(reach / LAG_STEP_S) + 3) * LAG_STEP_S
        self._steer = np.exp(2j * np.pi * centres[:, None] * self._lags[None, :])  # bands x lags
        az, el = np.meshgrid(np.arange(-180.0, 180.0, COARSE[0]), np.arange(-80.0, 80.1, COARSE[1]), indexing="ij")
        self._coarse = np.stack([az.ravel(), el.ravel()], 1)
        offsets = np.stack([a.ravel() for a in np.meshgrid(np.arange(-COARSE[0], COARSE[0] + 0.1, FINE[0]),
                                                            np.arange(-COARSE[1], COARSE[1] + 0.1, FINE[1]),
                                                            indexing="ij")], 1)
        fine = self._coarse[:, None, :] + offsets[None, :, :]
        fine[..., 0] = pepper.wrap_deg(fine[..., 0])
        fine[..., 1] = np.clip(fine[..., 1], -ELEVATION_LIMIT_DEG, ELEVATION_LIMIT_DEG)
        self._fine = fine  # coarse direction x its neighbourhood x (azimuth, elevation)
        self._coarse_taps = self._taps(self._coarse)
        self._fine_taps = self._taps(fine.reshape(-1, 2))

    def _taps(self, angles_deg: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Where each direction's time differences fall in the pairs' correlations, flattened (pair x
        lag), as the lower and upper neighbours and the weight of the upper one. In free field arrival at mic m
        from direction u leads by m.u / c, so pair (i, j) correlates at t_i - t_j = -(m_i - m_j).u / c."""
        lags_s = self._pair_lags(angles_deg)
        index = (lags_s - self._lags[0]) / LAG_STEP_S
        low = np.clip(np.floor(index).astype(int), 0, len(self._lags) - 2)
        flat = low + np.arange(len(self.pairs))[None, :] * len(self._lags)
        return flat, flat + 1, index - low

    def _pair_lags(self, angles_deg: np.ndarray) -> np.ndarray:
        """Each direction's t_i - t_j for every pair (directions x pairs)."""
        arrivals = self.arrival(_unit(angles_deg[:, 0], angles_deg[:, 1]))
        return arrivals[:, self.pairs[:, 0]] - arrivals[:, self.pairs[:, 1]]

    def correlations(self, spectra: np.ndarray, floor: np.ndarray | None = None) -> np.ndarray:
        """Each pair's GCC-PHAT on the lag grid (pairs x lags), about 1 at the lag of one clean source.
        ``floor``: the stationary noise's power at each microphone and bin (as ``spectra``); each band is
        then weighted by how far it rises above it, xi / (1 + xi) per microphone for the band's
        a posteriori SNR xi (Valin et al. 2004, ManyEars): bands a fan fills do not steer."""
        band = spectra[:, self._band]
        cross = band[self.pairs[:, 0]] * np.conj(band[self.pairs[:, 1]])
        cross *= 1.0 / np.maximum(np.abs(cross), 1e-30)  # the phase transform
        smoothed = cross.reshape(len(self.pairs), -1, SMOOTHING_BINS).sum(axis=2)
        if floor is None:
            return (smoothed @ self._steer).real / cross.shape[1]
        bands = lambda x: x.reshape(x.shape[0], -1, SMOOTHING_BINS).mean(axis=2)  # noqa: E731
        xi = np.maximum(bands(np.abs(band) ** 2) / np.maximum(bands(floor[:, self._band]), 1e-30) - 1.0, 0.0)
        zeta = xi / (1.0 + xi)
        w = zeta[self.pairs[:, 0]] * zeta[self.pairs[:, 1]]
        return ((smoothed * w) @ self._steer).real / np.maximum(SMOOTHING_BINS * w.sum(axis=1, keepdims=True), 1e-12)

    @staticmethod
    def _power(gcc: np.ndarray, taps: tuple[np.ndarray, np.ndarray, np.ndarray]) -> np.ndarray:
        low, high, frac = taps
        below = gcc.take(low)
        return (below + frac * (gcc.take(high) - below)).sum(axis=-1)

    def locate_spectra(self, spectra: np.ndarray, floor: np.ndarray | None = None) -> tuple[float, float, float]:
        """(azimuth deg, elevation deg, confidence 0..1) from the microphones' spectra (one rfft of
        ``size`` samples per row; ``floor`` as :meth:`correlations`); the confidence is the mean PHAT
        correlation of the pairs there."""
        gcc = self.correlations(spectra, floor).ravel()
        best = int(np.argmax(self._power(gcc, self._coarse_taps)))
        rows = slice(best * self._fine.shape[1], (best + 1) * self._fine.shape[1])
        power = self._power(gcc, tuple(taps[rows] for taps in self._fine_taps))
        k = int(np.argmax(power))
        azimuth, elevation = self._fine[best, k]
        return float(azimuth), float(elevation), float(min(max(power[k] / len(self.pairs), 0.0), 1.0))

    def locate(self, signals: np.ndarray) -> tuple[float, float, float]:
        """The same from time signals (``size`` samples per microphone)."""
        return self.locate_spectra(np.fft.rfft(signals, self.size, axis=1))
