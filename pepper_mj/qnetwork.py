"""The Q-network of the paper's Fig. 8 (6 -> h1 -> h2 -> 9 MLP) and its checkpoint file.

Beyond the paper a network may read inputs it computes itself from the state: whether the
sonar's d is within the interaction range (``range_input``, docs/paper-interpretation.md) and
whether the face is centred (``centred_input``), Eq. 7's two tests as exact steps, and whether a
body is centred with no face in view (``body_centred_input``), the watching of a person too far for
the face detector as an exact step too; and the action
it took last (``last_action``, a one-hot of nine), a step of memory the paper's state has not: a
robot that faces a wrong sound bearing with nobody in view can then sweep. With ``last_move`` the
memory is the last move: WAIT leaves it as it was, so in a world that does not change a WAIT is
asked again with the same input and stays a WAIT, as a memoryless policy's does.

A checkpoint is a ``torch.save`` of a dict holding only tensors, numbers,
strings and lists, loaded with ``weights_only=True``, so opening one never runs
code. It carries a SHA-256 digest of its content: a truncated, empty or edited
file is refused with a clear error. Files are written atomically, so a crash
while saving leaves the previous checkpoint intact.
"""

from __future__ import annotations

import hashlib
import io
import json
import os
import pickle
from dataclasses import dataclass
from pathlib import Path
from typing import Any
from zipfile import BadZipFile

import numpy as np
import torch
from torch import nn

from pepper_mj import settings
from pepper_mj.actions import N_ACTIONS, NO_ACTION, Action
from pepper_mj.checks import SettingError
from pepper_mj.files import atomic_write_bytes, existing_file
from pepper_mj.observation import FIELDS, NOT_SEEN, STATES
from pepper_mj.task import TaskConfig

STATE_SIZES = tuple(len(fields) for fields in STATES)
D_INDEX = FIELDS.index("d")
FX_INDEX, FY_INDEX, BX_INDEX = FIELDS.index("fx"), FIELDS.index("fy"), FIELDS.index("bx")

FORMAT = "pepper_mj.checkpoint/1"
ACTIVATIONS = {"sigmoid": nn.Sigmoid, "relu": nn.ReLU, "leaky_relu": nn.LeakyReLU}


class CheckpointError(ValueError):
    """A checkpoint that cannot be trusted or read."""


MAX_LAYER = 4096  # the largest hidden layer a checkpoint may ask for
MAX_MEMBERS = 64  # the most networks an ensemble checkpoint may hold


@dataclass(frozen=True)
class NetworkConfig:
    """The Q-network's shape and the inputs it computes for itself (an experiment's ``[network]``)."""

    hidden: tuple[int, int] = settings.knob((200, 100), low=1, high=MAX_LAYER)
    """Neurons in the two hidden layers (the paper's Table VI: 150-75, 200-100, 250-125)."""
    activation: str = "sigmoid"
    """Hidden activation: sigmoid, relu or leaky_relu (slope 0.01)."""
    dueling: bool = False
    """Beyond the paper: a dueling head (value + advantages)."""
    range_input: bool = False
    """Beyond the paper: also read whether d is within the interaction range, a flag computed from the
    state, so Eq. 7's step at d = 0.5 is exact (``QNetwork.range_input``)."""
    centred_input: bool = False
    """Beyond the paper: also read whether the face is centred (l_f below Eq. 7's threshold)."""
    body_centred_input: bool = False
    """Beyond the paper: also read whether, with no face in view, the body is centred across it (|bx|
    below Eq. 7's threshold, ``task.body_watched``): where the camera resolves faces only so far, WAIT
    watches such a far person, and a smooth network blurs that step at |bx| = 0.25 as it blurs the
    face's."""
    last_action: bool = False
    """Beyond the paper: also read the previous action, one step of memory (the policy is then asked
    one state at a time): facing a wrong sound bearing with nobody in view, it can keep sweeping the
    way it was turning instead of turning back and forth."""
    last_move: bool = False
    """With ``last_action``: WAIT leaves the remembered action as it was, so a WAIT in a world that
    does not change stays a WAIT (on a robot, watching is WAIT after WAIT)."""

    def __post_init__(self) -> None:
        settings.check(self)
        if self.activation not in ACTIVATIONS:
            raise SettingError("NetworkConfig.activation", f"must be one of {', '.join(ACTIVATIONS)}, "
                             f"got {self.activation!r}")
        if self.last_move and not self.last_action:
            raise SettingError("NetworkConfig.last_move", "says what the last-action input remembers: "
                               "set last_action too")

    def build(self, inputs: int, task: TaskConfig) -> QNetwork:
        """The network over ``inputs`` state values, its flags at ``task``'s thresholds."""
        return QNetwork(self.hidden, self.activation, self.dueling, inputs,
                        range_input=task.interaction_distance if self.range_input else None,
                        centred_input=task.centred_threshold if self.centred_input else None,
                        body_centred_input=task.centred_threshold if self.body_centred_input else None,
                        last_action=self.last_action, last_move=self.last_move)


def all_finite(net: nn.Module) -> bool:
    """Every weight is a finite number (a diverged training leaves NaN or inf)."""
    return all(bool(torch.isfinite(p).all()) for p in net.parameters())


class QNetwork(nn.Module):
    """Q(s, .) for the nine actions; optionally a dueling head (value + advantages)."""

    def __init__(self, hidden: tuple[int, int] = (200, 100), activation: str = "sigmoid", dueling: bool = False,
                 inputs: int = len(FIELDS), range_input: float | None = None, last_action: bool = False,
                 centred_input: float | None = None, last_move: bool = False,
                 body_centred_input: float | None = None):
        super().__init__()
        if last_move and not last_action:
            raise ValueError("last_move says what the last-action input remembers: it needs last_action")
        if inputs not in STATE_SIZES:
            raise ValueError(f"a Q-network reads the 6-D state, 7 values with the voice cue or 8 with the motion cue, "
                             f"not {inputs!r}")
        if activation not in ACTIVATIONS:
            raise ValueError(f"unknown activation {activation!r}: use one of {', '.join(ACTIVATIONS)}")
        if len(hidden) != 2 or min(hidden) < 1:
            raise ValueError(f"hidden must be two positive layer sizes, got {hidden!r}")
        if range_input is not None and not 0.0 < range_input < 1.0:
            raise ValueError(f"range_input is the interaction range on d's 0..1 scale, got {range_input!r}")
        if centred_input is not None and not 0.0 < centred_input < 1.0:
            raise ValueError(f"centred_input is Eq. 7's centring threshold on l_f, got {centred_input!r}")
        if body_centred_input is not None and not 0.0 < body_centred_input < 1.0:
            raise ValueError(f"body_centred_input is Eq. 7's centring threshold on |bx|, got {body_centred_input!r}")
        act = ACTIVATIONS[activation]
        self.hidden = (int(hidden[0]), int(hidden[1]))
        self.activation = activation
        self.dueling = dueling
        self.inputs = inputs
        self.range_input = None if range_input is None else float(range_input)
        self.centred_input = None if centred_input is None else float(centred_input)
        self.body_centred_input = None if body_centred_input is None else float(body_centred_input)
        self.last_action = bool(last_action)
        self.last_move = bool(last_move)
        self.flags = (self.range_input, self.centred_input, self.body_centred_input)
        """The thresholds of the flags it computes (None: not read); networks alike here read alike."""
        self.features = inputs + sum(f is not None for f in self.flags) + (N_ACTIONS if self.last_action else 0)
        """Width of the first layer: the state, the in-range and centred flags asked for, and the
        one-hot last action when ``last_action``."""
        self.body = nn.Sequential(nn.Linear(self.features, self.hidden[0]), act(), nn.Linear(*self.hidden), act())
        self.head = nn.Linear(self.hidden[1], N_ACTIONS + (1 if dueling else 0))

    def network_input(self, states: np.ndarray, last_actions: np.ndarray | None = None) -> np.ndarray:
        """What the first layer reads for a (N, inputs) batch of states: the states themselves, then
        with ``range_input`` one more column, +1 where d <= range_input (Eq. 7's "close") and -1
        beyond (a smooth network blurs the step of Eq. 7 at the range edge into a band where neither
        INTERACT nor WAIT wins and the robot dithers; the flag makes that step exact), with
        ``centred_input`` +1 where the face's l_f = hypot(fx, fy) < centred_input (Eq. 7's
        "centred", the same blur at the circle's edge) and -1 elsewhere, with ``body_centred_input``
        +1 where no face is seen and the body's |bx| < body_centred_input and -1 elsewhere, then with
        ``last_action``
        the one-hot of each row's previous action (``NO_ACTION``, an episode's first step, is all
        zeros)."""
        x = np.asarray(states, dtype=np.float32).reshape(-1, self.inputs)
        columns = [x]
        if self.range_input is not None:
            columns.append(_flag(x[:, D_INDEX] <= np.float32(self.range_input)))
        if self.centred_input is not None:
            columns.append(_flag(np.hypot(x[:, FX_INDEX], x[:, FY_INDEX]) < np.float32(self.centred_input)))
        if self.body_centred_input is not None:
            no_face = (x[:, FX_INDEX] == NOT_SEEN) & (x[:, FY_INDEX] == NOT_SEEN)
            columns.append(_flag(no_face & (np.abs(x[:, BX_INDEX]) < np.float32(self.body_centred_input))))
        if self.last_action:
            columns.append(one_hot_actions(_last_actions(last_actions, len(x))))
        return columns[0] if len(columns) == 1 else np.concatenate(columns, axis=1)

    def forward(self, obs: torch.Tensor, last_actions: torch.Tensor | None = None) -> torch.Tensor:
        """Q-values of a batch of states (and, for a ``last_action`` network, each row's previous
        action: a long tensor, ``NO_ACTION`` at an episode's first step)."""
        columns = [obs]
        if self.range_input is not None:
            columns.append(torch.where(obs[..., D_INDEX: D_INDEX + 1] <= self.range_input, 1.0, -1.0).to(obs.dtype))
        if self.centred_input is not None:
            l_f = torch.hypot(obs[..., FX_INDEX: FX_INDEX + 1], obs[..., FY_INDEX: FY_INDEX + 1])
            columns.append(torch.where(l_f < self.centred_input, 1.0, -1.0).to(obs.dtype))
        if self.body_centred_input is not None:
            no_face = (obs[..., FX_INDEX: FX_INDEX + 1] == NOT_SEEN) & (obs[..., FY_INDEX: FY_INDEX + 1] == NOT_SEEN)
            centred = no_face & (obs[..., BX_INDEX: BX_INDEX + 1].abs() < self.body_centred_input)
            columns.append(torch.where(centred, 1.0, -1.0).to(obs.dtype))
        if self.last_action:
            if last_actions is None:
                raise ValueError("this network reads the last action too: pass last_actions")
            hot = torch.nn.functional.one_hot(last_actions.clamp(min=0), N_ACTIONS).to(obs.dtype)
            columns.append(hot * (last_actions >= 0).unsqueeze(-1).to(obs.dtype))
        out = self.head(self.body(torch.cat(columns, dim=-1) if len(columns) > 1 else obs))
        if not self.dueling:
            return out
        value, advantage = out[..., :1], out[..., 1:]
        return value + advantage - advantage.mean(dim=-1, keepdim=True)

    def remember(self, last: int, action: int) -> int:
        """The previous action the next input holds, after ``action`` (``last`` before it): the action
        itself, or with ``last_move`` what was there when ``action`` is WAIT."""
        return last if self.last_move and action == Action.WAIT else int(action)

    def architecture(self) -> dict[str, Any]:
        arch = {"hidden": list(self.hidden), "activation": self.activation, "dueling": self.dueling}
        if self.inputs != len(FIELDS):  # a 6-input network's description stays what earlier checkpoints hold
            arch["inputs"] = self.inputs
        if self.range_input is not None:
            arch["range_input"] = self.range_input
        if self.centred_input is not None:
            arch["centred_input"] = self.centred_input
        if self.body_centred_input is not None:
            arch["body_centred_input"] = self.body_centred_input
        if self.last_action:
            arch["last_action"] = True
        if self.last_move:
            arch["last_move"] = True
        return arch

    @classmethod
    def from_architecture(cls, arch: Any) -> QNetwork:
        """The network a checkpoint describes, after checking the description (a crafted one must not
        allocate 160 GB or pass booleans as layer sizes)."""
        hidden = arch.get("hidden") if isinstance(arch, dict) else None
        if (
            not isinstance(hidden, list)
            or len(hidden) != 2
            or not all(type(n) is int and 1 <= n <= MAX_LAYER for n in hidden)
            or arch.get("activation") not in ACTIVATIONS
            or not isinstance(arch.get("dueling", False), bool)
            or arch.get("inputs", len(FIELDS)) not in STATE_SIZES
            or type(arch.get("inputs", len(FIELDS))) is not int
            or not _threshold_ok(arch.get("range_input"))
            or not _threshold_ok(arch.get("centred_input"))
            or not _threshold_ok(arch.get("body_centred_input"))
            or not isinstance(arch.get("last_action", False), bool)
            or not isinstance(arch.get("last_move", False), bool)
            or (arch.get("last_move", False) and not arch.get("last_action", False))
        ):
            raise CheckpointError(f"checkpoint architecture is malformed: {arch!r} (two layer sizes 1..{MAX_LAYER}, "
                                  f"an activation of {', '.join(ACTIVATIONS)}, 6, 7 or 8 inputs, a range_input, "
                                  "a centred_input and a body_centred_input within (0, 1), last_action true or "
                                  "false, last_move only with last_action)")
        return cls(tuple(hidden), arch["activation"], arch.get("dueling", False), arch.get("inputs", len(FIELDS)),
                   arch.get("range_input"), arch.get("last_action", False), arch.get("centred_input"),
                   arch.get("last_move", False), arch.get("body_centred_input"))


def one_hot_actions(actions: np.ndarray) -> np.ndarray:
    """(N, 9) one-hot rows of action indices; ``NO_ACTION`` rows are all zeros."""
    actions = np.asarray(actions, dtype=np.int64).reshape(-1)
    hot = np.zeros((len(actions), N_ACTIONS), dtype=np.float32)
    taken = actions >= 0
    hot[np.flatnonzero(taken), actions[taken]] = 1.0
    return hot


def _last_actions(last_actions: np.ndarray | None, rows: int) -> np.ndarray:
    if last_actions is None:
        raise ValueError("this network reads the last action too: pass last_actions")
    actions = np.asarray(last_actions, dtype=np.int64).reshape(-1)
    if actions.shape != (rows,) or np.any((actions < NO_ACTION) | (actions >= N_ACTIONS)):
        raise ValueError(f"last_actions must be {rows} action indices in -1..{N_ACTIONS - 1}, got {actions.tolist()}")
    return actions


def _flag(condition: np.ndarray) -> np.ndarray:
    """A (N, 1) column of +1 where ``condition`` holds, -1 elsewhere."""
    return np.where(condition, np.float32(1.0), np.float32(-1.0))[:, None]


def _threshold_ok(value: Any) -> bool:
    return value is None or (type(value) in (int, float) and 0.0 < value < 1.0)


def _digest(tensors: dict[str, Any], meta_json: str) -> str:
    """SHA-256 over the metadata and every tensor (name, dtype, shape, bytes), in name order."""
    h = hashlib.sha256(meta_json.encode())
    flat = _flatten(tensors)
    for name in sorted(flat):
        t = flat[name]
        h.update(name.encode())
        h.update(str(t.dtype).encode())
        h.update(str(tuple(t.shape)).encode())
        h.update(t.detach().cpu().contiguous().numpy().tobytes())
    return h.hexdigest()


def _flatten(tree: Any, prefix: str = "") -> dict[str, torch.Tensor]:
    """Every tensor of a nested dict/list, keyed by its path."""
    out: dict[str, torch.Tensor] = {}
    if isinstance(tree, torch.Tensor):
        out[prefix] = tree
    elif isinstance(tree, dict):
        for key, value in tree.items():
            out.update(_flatten(value, f"{prefix}/{key}"))
    elif isinstance(tree, (list, tuple)):
        for i, value in enumerate(tree):
            out.update(_flatten(value, f"{prefix}/{i}"))
    return out


def save_checkpoint(path: str | os.PathLike[str], tensors: dict[str, Any], meta: dict[str, Any]) -> None:
    """Write ``tensors`` (nested dicts of tensors and plain values) and JSON ``meta`` atomically."""
    meta_json = json.dumps(meta, sort_keys=True)
    payload = {"format": FORMAT, "meta": meta_json, "tensors": tensors, "digest": _digest(tensors, meta_json)}
    buffer = io.BytesIO()
    torch.save(payload, buffer)
    atomic_write_bytes(path, buffer.getvalue())


def load_checkpoint(path: str | os.PathLike[str]) -> tuple[dict[str, Any], dict[str, Any]]:
    """Read a checkpoint written by :func:`save_checkpoint`; returns (tensors, meta)."""
    file = Path(path)
    existing_file(file, "checkpoint", CheckpointError)
    if file.stat().st_size == 0:
        raise CheckpointError(f"checkpoint {file} is empty")
    try:
        payload = torch.load(file, map_location="cpu", weights_only=True)
    except pickle.UnpicklingError as exc:
        raise CheckpointError(f"checkpoint {file} holds something other than tensors and plain data; refused") from exc
    except (RuntimeError, EOFError, BadZipFile, OSError, ValueError, KeyError, IndexError, TypeError,
            AttributeError, UnicodeDecodeError) as exc:  # what torch's unpickler raises on arbitrary bytes
        raise CheckpointError(f"checkpoint {file} is truncated or not a checkpoint ({type(exc).__name__})") from exc
    if not isinstance(payload, dict) or payload.get("format") != FORMAT:
        raise CheckpointError(f"{file} is not a pepper_mj checkpoint")
    meta_json, tensors = payload.get("meta"), payload.get("tensors")
    if not isinstance(meta_json, str) or not isinstance(tensors, dict):
        raise CheckpointError(f"checkpoint {file} is malformed")
    if payload.get("digest") != _digest(tensors, meta_json):
        raise CheckpointError(f"checkpoint {file} failed its integrity check (corrupt or modified)")
    return tensors, json.loads(meta_json)


def networks_from_checkpoint(path: str | os.PathLike[str]) -> tuple[list[QNetwork], dict[str, Any]]:
    """The Q-network(s) in a checkpoint: one ("q", a trainer checkpoint or policy) or an ensemble
    ("ensemble", a list of weights of one architecture whose Q-values a policy averages)."""
    tensors, meta = load_checkpoint(path)
    members = tensors.get("ensemble", [tensors["q"]] if "q" in tensors else None)
    if not isinstance(meta, dict) or not isinstance(members, list) or not members or "architecture" not in meta:
        raise CheckpointError(f"checkpoint {path} holds no Q-network")
    if len(members) > MAX_MEMBERS:
        raise CheckpointError(f"checkpoint {path} holds an ensemble of {len(members)} networks; at most {MAX_MEMBERS}")
    nets = []
    for weights in members:
        net = QNetwork.from_architecture(meta["architecture"])
        try:
            net.load_state_dict(weights)
        except (RuntimeError, TypeError, AttributeError, KeyError) as exc:
            arch = meta["architecture"]
            raise CheckpointError(f"checkpoint {path}: weights do not fit the architecture {arch}") from exc
        if not all_finite(net):
            raise CheckpointError(f"checkpoint {path} holds weights that are NaN or infinite (a diverged training); "
                                  "refused")
        net.eval()
        nets.append(net)
    return nets, meta


def numpy_params(net: QNetwork) -> list[np.ndarray]:
    """Zero-copy numpy views of the network's weights and biases, layer by layer."""
    layers = [net.body[0], net.body[2], net.head]
    return [t.detach().numpy() for layer in layers for t in (layer.weight, layer.bias)]
