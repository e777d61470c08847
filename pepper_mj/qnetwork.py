"""The Q-network of the paper's Fig. 8 (6 -> h1 -> h2 -> 9 MLP) and its checkpoint file.

Beyond the paper a network may read one more input it computes itself from the state: whether
the sonar's d is within the interaction range (``range_input``, docs/paper-interpretation.md).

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
from pathlib import Path
from typing import Any
from zipfile import BadZipFile

import numpy as np
import torch
from torch import nn

from pepper_mj.actions import N_ACTIONS
from pepper_mj.files import atomic_write_bytes
from pepper_mj.observation import FIELDS, VOICE_FIELDS

D_INDEX = FIELDS.index("d")

FORMAT = "pepper_mj.checkpoint/1"
ACTIVATIONS = {"sigmoid": nn.Sigmoid, "relu": nn.ReLU, "leaky_relu": nn.LeakyReLU}


class CheckpointError(ValueError):
    """A checkpoint that cannot be trusted or read."""


MAX_LAYER = 4096  # the largest hidden layer a checkpoint may ask for


def all_finite(net: nn.Module) -> bool:
    """Every weight is a finite number (a diverged training leaves NaN or inf)."""
    return all(bool(torch.isfinite(p).all()) for p in net.parameters())


class QNetwork(nn.Module):
    """Q(s, .) for the nine actions; optionally a dueling head (value + advantages)."""

    def __init__(self, hidden: tuple[int, int] = (200, 100), activation: str = "sigmoid", dueling: bool = False,
                 inputs: int = len(FIELDS), range_input: float | None = None):
        super().__init__()
        if inputs not in (len(FIELDS), len(VOICE_FIELDS)):
            raise ValueError(f"a Q-network reads the 6-D state, or 7 values with the voice cue, not {inputs!r}")
        if activation not in ACTIVATIONS:
            raise ValueError(f"unknown activation {activation!r}: use one of {', '.join(ACTIVATIONS)}")
        if len(hidden) != 2 or min(hidden) < 1:
            raise ValueError(f"hidden must be two positive layer sizes, got {hidden!r}")
        if range_input is not None and not 0.0 < range_input < 1.0:
            raise ValueError(f"range_input is the interaction range on d's 0..1 scale, got {range_input!r}")
        act = ACTIVATIONS[activation]
        self.hidden = (int(hidden[0]), int(hidden[1]))
        self.activation = activation
        self.dueling = dueling
        self.inputs = inputs
        self.range_input = None if range_input is None else float(range_input)
        self.features = inputs + (self.range_input is not None)
        """Width of the first layer: the state, plus the in-range flag when ``range_input``."""
        self.body = nn.Sequential(nn.Linear(self.features, self.hidden[0]), act(), nn.Linear(*self.hidden), act())
        self.head = nn.Linear(self.hidden[1], N_ACTIONS + (1 if dueling else 0))

    def network_input(self, states: np.ndarray) -> np.ndarray:
        """What the first layer reads for a (N, inputs) batch of states: the states themselves, or
        with ``range_input`` one more column, +1 where d <= range_input (Eq. 7's "close") and -1
        beyond. A smooth network blurs the step of Eq. 7 at the range edge into a band where neither
        INTERACT nor WAIT wins and the robot dithers; the flag makes that step exact."""
        x = np.asarray(states, dtype=np.float32).reshape(-1, self.inputs)
        if self.range_input is None:
            return x
        flag = np.where(x[:, D_INDEX] <= np.float32(self.range_input), np.float32(1.0), np.float32(-1.0))
        return np.concatenate((x, flag[:, None]), axis=1)

    def forward(self, obs: torch.Tensor) -> torch.Tensor:
        if self.range_input is not None:
            flag = torch.where(obs[..., D_INDEX: D_INDEX + 1] <= self.range_input, 1.0, -1.0).to(obs.dtype)
            obs = torch.cat((obs, flag), dim=-1)
        out = self.head(self.body(obs))
        if not self.dueling:
            return out
        value, advantage = out[..., :1], out[..., 1:]
        return value + advantage - advantage.mean(dim=-1, keepdim=True)

    @property
    def voice_cue(self) -> bool:
        """The network reads the voice cue (7 inputs)."""
        return self.inputs == len(VOICE_FIELDS)

    def architecture(self) -> dict[str, Any]:
        arch = {"hidden": list(self.hidden), "activation": self.activation, "dueling": self.dueling}
        if self.voice_cue:  # a 6-input network's description stays what earlier checkpoints hold
            arch["inputs"] = self.inputs
        if self.range_input is not None:
            arch["range_input"] = self.range_input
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
            or arch.get("inputs", len(FIELDS)) not in (len(FIELDS), len(VOICE_FIELDS))
            or type(arch.get("inputs", len(FIELDS))) is not int
            or not _range_input_ok(arch.get("range_input"))
        ):
            raise CheckpointError(f"checkpoint architecture is malformed: {arch!r} (two layer sizes 1..{MAX_LAYER}, "
                                  f"an activation of {', '.join(ACTIVATIONS)}, 6 or 7 inputs, a range_input "
                                  "within (0, 1))")
        return cls(tuple(hidden), arch["activation"], arch.get("dueling", False), arch.get("inputs", len(FIELDS)),
                   arch.get("range_input"))


def _range_input_ok(value: Any) -> bool:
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
    if not file.is_file():
        raise CheckpointError(f"checkpoint {file} does not exist")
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
