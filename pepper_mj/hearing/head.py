"""The head the microphones sit on: a rigid sphere that shadows, diffracts and delays what reaches each one.

A plane wave from direction u reaching a rigid sphere of radius a gives, at a point of its surface at
angle theta from u, the pressure (relative to the free field's at the sphere's centre, the sphere
absent)

    H(mu, theta) = -(1 / mu^2) sum_m (2m + 1) (-i)^(m+1) P_m(cos theta) / h'_m(mu),   mu = omega a / c,

the far-field limit of Duda & Martens' range-dependent series (JASA 104, 1998), with h_m the
spherical Hankel function of the first kind in the e^(-i omega t) convention; numpy's FFT (a delay
tau is e^(-i omega tau)) takes its complex conjugate. Callers stand a metre or more from a 9 cm head
(r / a > 11), where the range dependence is a fraction of a dB. H tends to 1 at low frequency (the
head too small to matter), to pressure doubling facing the source at high frequency, and its phase
gives the interaural delay of Kuhn (3 a sin(theta) / c at low frequency) and Woodworth
(a (theta + sin(theta)) / c at high).
"""

from __future__ import annotations

import numpy as np

THETA_STEP_DEG = 0.5
STEERING_HZ = (300.0, 4000.0)
"""The band whose group delay a localiser steers by (where speech is loud)."""


class RigidSphere:
    """H tabulated for a sphere of ``radius_m`` at the bins of an ``size``-sample rfft at ``fs``."""

    def __init__(self, radius_m: float, fs: float, size: int, speed_m_s: float) -> None:
        from scipy.special import eval_legendre, spherical_jn, spherical_yn  # loaded where a head is heard

        self.radius_m = radius_m
        mu = 2.0 * np.pi * np.fft.rfftfreq(size, 1.0 / fs) * radius_m / speed_m_s
        self._theta = np.radians(np.arange(0.0, 180.0 + THETA_STEP_DEG / 2, THETA_STEP_DEG))
        orders = np.arange(int(mu.max()) + 25)
        safe = np.maximum(mu, 1e-3)[None, :]
        dh = spherical_jn(orders[:, None], safe, derivative=True) + 1j * spherical_yn(orders[:, None], safe,
                                                                                       derivative=True)
        weights = (2 * orders + 1)[:, None] * (-1j) ** (orders[:, None] + 1) / dh  # orders x bins
        legendre = eval_legendre(orders[None, :], np.cos(self._theta)[:, None])  # angles x orders
        table = -(legendre @ weights) / safe**2
        table[:, mu < 1e-3] = 1.0
        self.table = np.conj(table)
        """H at every tabulated angle (rows, 0-180 deg) and bin (columns), in numpy's convention."""
        f = np.fft.rfftfreq(size, 1.0 / fs)
        band = (f >= STEERING_HZ[0]) & (f <= STEERING_HZ[1])
        omega = 2.0 * np.pi * f[band] - 2.0 * np.pi * f[band].mean()
        phase = np.unwrap(np.angle(self.table[:, band]), axis=1)
        self._advance = (phase - phase.mean(axis=1, keepdims=True)) @ omega / np.sum(omega**2)

    def advance_s(self, cos_theta: np.ndarray) -> np.ndarray:
        """How much earlier than at the centre a plane wave's group arrives at each angle (any shape): the
        slope of H's phase over the speech band, :data:`STEERING_HZ` (3 a cos(theta) / 2c at low
        frequency, nearer a cos(theta) / c facing the wave at high)."""
        return self._between_rows(self._advance, cos_theta)

    def response(self, cos_theta: np.ndarray) -> np.ndarray:
        """H at each angle given by its cosine (any shape), per bin: linear in the angle between rows."""
        return self._between_rows(self.table, cos_theta)

    def _between_rows(self, rows: np.ndarray, cos_theta: np.ndarray) -> np.ndarray:
        at = np.arccos(np.clip(cos_theta, -1.0, 1.0)) / np.radians(THETA_STEP_DEG)
        low = np.minimum(at.astype(int), len(self._theta) - 2)
        frac = (at - low).reshape(at.shape + (1,) * (rows.ndim - 1))
        return rows[low] * (1.0 - frac) + rows[low + 1] * frac
