"""The learner's small work as compiled loops (numba), one pass each.

Why: after the big matrix products and the sigmoid, an update of the paper's
6-200-100-9 net was about sixty small numpy calls (Adam's thirteen passes over
the parameters, the TD target, the loss and its gradient, the activations'
derivatives, the bias gradients, the 9-output and 6-input layers' products),
each costing 2-6 µs of call and memory traffic for microseconds of
arithmetic; and the trainer's greedy action on one state cost 50-85 µs of
numpy calls. Here each is one loop that reads its inputs once. The
200 x 100 layer's products stay with BLAS and the sigmoid with torch (a
scalar ``exp`` in a loop is slower than torch's vectorised one).

``tests/test_learner.py`` checks them: whole updates against torch autograd
and ``torch.optim.Adam`` (every activation, Dueling, Huber, clipping), the
greedy action against ``DQNPolicy``, and the memo's stale-row search through
``TargetMemo``. ``cache=True`` keeps the compiled code in ``__pycache__``, so
only the first run on a machine pays the compile time (about 8 s).
"""

from __future__ import annotations

import numba
import numpy as np

ACTIVATION_CODES = {"sigmoid": 0, "relu": 1, "leaky_relu": 2}


@numba.njit(cache=True, error_model="numpy")
def adam_step(
    flat: np.ndarray, grad: np.ndarray, m: np.ndarray, v: np.ndarray,
    lr: float, beta1: float, beta2: float, eps: float, step: int,
) -> None:  # fmt: skip
    """torch.optim.Adam's update (no weight decay, no amsgrad), in float32 like torch's kernel."""
    b1, b2 = np.float32(beta1), np.float32(beta2)
    one = np.float32(1.0)
    step_size = np.float32(lr / (1.0 - beta1**step))
    root_correction = np.float32(np.sqrt(1.0 - beta2**step))
    e = np.float32(eps)
    for i in range(flat.size):
        g = grad[i]
        m[i] = b1 * m[i] + (one - b1) * g
        v[i] = b2 * v[i] + (one - b2) * g * g
        flat[i] -= step_size * m[i] / (np.sqrt(v[i]) / root_correction + e)


@numba.njit(cache=True, error_model="numpy")
def double_dqn_targets(
    online_next: np.ndarray, target_next: np.ndarray, rewards: np.ndarray, terminals: np.ndarray, gamma: float
) -> np.ndarray:
    """y = r + gamma * Q_target(s', argmax_a Q_online(s', a)); y = r where s' is terminal."""
    n, n_actions = online_next.shape
    y = np.empty(n, dtype=np.float32)
    for i in range(n):
        best = 0
        for a in range(1, n_actions):
            if online_next[i, a] > online_next[i, best]:  # first maximum, as numpy's argmax
                best = a
        y[i] = rewards[i] + gamma * (1.0 - terminals[i]) * target_next[i, best]
    return y


@numba.njit(cache=True, error_model="numpy")
def td_loss_and_grad(q: np.ndarray, actions: np.ndarray, y: np.ndarray, huber: bool, d_q: np.ndarray) -> float:
    """Mean MSE (or smooth-L1, beta 1) between Q(s, a) and y; dL/dQ written into ``d_q`` (zero elsewhere)."""
    n = len(actions)
    d_q[:] = 0.0
    total = 0.0
    for i in range(n):
        error = q[i, actions[i]] - y[i]
        if not huber:
            total += error * error
            d_q[i, actions[i]] = 2.0 * error / n
        elif abs(error) < 1.0:
            total += 0.5 * error * error
            d_q[i, actions[i]] = error / n
        else:
            total += abs(error) - 0.5
            d_q[i, actions[i]] = (1.0 if error > 0 else -1.0) / n
    return total / n


@numba.njit(cache=True, error_model="numpy", inline="always")
def _through_activation(d: float, h: float, activation: int, leaky_slope: float) -> float:
    """dL/dz from dL/dh and the activation's output h (z > 0 exactly where h > 0 for (leaky) ReLU)."""
    if activation == 0:
        return d * h * (np.float32(1.0) - h)
    if h > 0:
        return d
    return np.float32(0.0) if activation == 1 else d * np.float32(leaky_slope)


@numba.njit(cache=True, error_model="numpy")
def output_layer_backward(
    d_out: np.ndarray, h2: np.ndarray, w3: np.ndarray, activation: int, leaky_slope: float,
    gw3: np.ndarray, gb3: np.ndarray, gb2: np.ndarray,
) -> np.ndarray:  # fmt: skip
    """From dL/dout (N, 9 or 10) to dL/dz2 (returned); the output layer's and layer 2's bias gradients.

    gw3 = d_out^T h2, gb3 = sum of d_out, dh2 = d_out w3, then through the
    activation, summed into gb2. Zero entries of d_out (all but the taken
    action's, without Dueling) are skipped.
    """
    rows, outs = d_out.shape
    width = h2.shape[1]
    gw3[:] = 0.0
    gb3[:] = 0.0
    gb2[:] = 0.0
    d_z2 = np.zeros((rows, width), dtype=np.float32)
    for r in range(rows):
        for a in range(outs):
            d = d_out[r, a]
            if d == 0:
                continue
            gb3[a] += d
            for j in range(width):
                gw3[a, j] += d * h2[r, j]
                d_z2[r, j] += d * w3[a, j]
        for j in range(width):
            d_z2[r, j] = _through_activation(d_z2[r, j], h2[r, j], activation, leaky_slope)
            gb2[j] += d_z2[r, j]
    return d_z2


@numba.njit(cache=True, error_model="numpy")
def first_layer_backward(
    dh1: np.ndarray, h1: np.ndarray, x: np.ndarray, activation: int, leaky_slope: float,
    gw1: np.ndarray, gb1: np.ndarray,
) -> None:  # fmt: skip
    """From dL/dh1 (N, h1) to layer 1's gradients: gw1 = dz1^T x, gb1 = sum of dz1 (6 inputs: no BLAS needed)."""
    rows, width = dh1.shape
    inputs = x.shape[1]
    by_input = np.zeros((inputs, width), dtype=np.float32)  # gw1 transposed: the inner loop runs along width
    gb1[:] = 0.0
    for r in range(rows):
        for c in range(width):
            dh1[r, c] = _through_activation(dh1[r, c], h1[r, c], activation, leaky_slope)
            gb1[c] += dh1[r, c]
        for k in range(inputs):
            xv = x[r, k]
            for c in range(width):
                by_input[k, c] += xv * dh1[r, c]
    gw1[:] = by_input.T


@numba.njit(cache=True, error_model="numpy")
def stale_memo_rows(keys: np.ndarray, slots: np.ndarray, next_obs: np.ndarray) -> np.ndarray:
    """Rows of the batch whose slot's key differs from its s' (first row per slot); their keys are updated."""
    stale = np.empty(len(slots), dtype=np.int64)
    count = 0
    for i in range(len(slots)):
        s = slots[i]
        for k in range(keys.shape[1]):
            if keys[s, k] != next_obs[i, k]:  # NaN (never filled) differs from everything
                keys[s, :] = next_obs[i, :]
                stale[count] = i
                count += 1
                break
    return stale[:count]


@numba.njit(cache=True, error_model="numpy", fastmath={"reassoc", "nsz"})
def greedy_action(
    w1: np.ndarray, b1: np.ndarray, w2: np.ndarray, b2: np.ndarray, w3: np.ndarray, b3: np.ndarray,
    activation: int, leaky_slope: float, dueling: bool, x: np.ndarray,
) -> int:  # fmt: skip
    """argmax_a Q(x, a) for one state: ``pepper_mj.mlp.forward`` for a single row, without the per-call cost.

    The trainer acts once per environment step; numpy's forward pass costs
    30-80 µs there, almost all of it call overhead. ``reassoc`` lets the dot
    products vectorise (the sums are added in another order than BLAS's, which
    changes Q by float rounding only).
    """
    h = x.astype(np.float32)
    for w, b in ((w1, b1), (w2, b2)):
        z = np.empty(len(b), dtype=np.float32)
        for i in range(len(b)):
            total = b[i]
            for j in range(len(h)):
                total += w[i, j] * h[j]
            if activation == 0:
                total = np.float32(1.0) / (np.float32(1.0) + np.exp(-total))
            elif total < 0:
                total = np.float32(0.0) if activation == 1 else total * np.float32(leaky_slope)
            z[i] = total
        h = z
    out = np.empty(len(b3), dtype=np.float32)
    for i in range(len(b3)):
        total = b3[i]
        for j in range(len(h)):
            total += w3[i, j] * h[j]
        out[i] = total
    q = out[1:] if dueling else out  # V + A - mean(A) has the argmax of A
    best = 0
    for a in range(1, len(q)):
        if q[a] > q[best]:
            best = a
    return best
