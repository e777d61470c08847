"""The Q-network's forward pass on numpy arrays, shared by the policy and the learner.

The weights are numpy views of a :class:`~pepper_mj.qnetwork.QNetwork`'s
parameters (zero copy), so a torch checkpoint, a deployed policy and the
trainer all see one set of numbers. Matrix products go through numpy's BLAS;
the sigmoid through torch's vectorised kernel, in place (numpy's ``exp`` and
``tanh`` are two to three times slower).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import torch

LEAKY_SLOPE = 0.01  # torch.nn.LeakyReLU's default


def activate(z: np.ndarray, activation: str) -> np.ndarray:
    """The hidden activation, overwriting ``z`` (a fresh array owned by the caller)."""
    if activation == "sigmoid":
        t = torch.from_numpy(z)
        torch.sigmoid(t, out=t)
        return z
    if activation == "relu":
        return np.maximum(z, 0.0, out=z)
    if activation == "leaky_relu":
        return np.where(z > 0, z, LEAKY_SLOPE * z)
    raise ValueError(f"unknown activation {activation!r}")


def forward(
    params: Sequence[np.ndarray], activation: str, dueling: bool, x: np.ndarray, cache: list | None = None
) -> np.ndarray:
    """Q-values for a batch ``x`` (N, 6) -> (N, 9); ``cache`` receives (x, h1, h2) for backprop."""
    w1, b1, w2, b2, w3, b3 = params
    z1 = x @ w1.T
    z1 += b1
    h1 = activate(z1, activation)
    z2 = h1 @ w2.T
    z2 += b2
    h2 = activate(z2, activation)
    out = h2 @ w3.T
    out += b3
    if cache is not None:
        cache[:] = (x, h1, h2)
    if dueling:
        return out[:, :1] + out[:, 1:] - out[:, 1:].mean(axis=1, keepdims=True)
    return out
