"""Policies: anything that maps the 6-D state to one of the nine actions.

``load(SPEC)`` resolves ``builtin:NAME`` or a checkpoint path. A loaded policy
says what it needs: its ``spec``, the ``state`` it reads (the paper's six
values, or seven with the voice cue), the ``world_options`` that give that
state, and whether it has ``memory`` (then it is asked one state at a time and
``reset`` at every episode start). A policy needs only numpy (and torch for
learned ones), never the training package, so a robot laptop can run it.

* :mod:`~pepper_mj.policy.base`: what a policy is and declares;
* :mod:`~pepper_mj.policy.learned`: a Q-network's (or an ensemble's) greedy actions;
* :mod:`~pepper_mj.policy.scripted`: the hand-written oracle;
* :mod:`~pepper_mj.policy.baselines`: basic awareness and random.
"""

from __future__ import annotations

from pathlib import Path

from pepper_mj.files import existing_file
from pepper_mj.policy.base import OwnPose, Policy
from pepper_mj.policy.baselines import BasicAwarenessPolicy, RandomPolicy
from pepper_mj.policy.learned import DQNPolicy, load_checkpoint_policy
from pepper_mj.policy.scripted import ScriptedPolicy

__all__ = ["SHIPPED", "BasicAwarenessPolicy", "DQNPolicy", "OwnPose", "Policy", "RandomPolicy", "ScriptedPolicy",
           "builtin_names", "checkpoint_file", "load", "loadable"]


def loadable(spec: str) -> bool:
    """``spec`` names a policy :func:`load` can find in another process (a built-in or a file)."""
    return spec.startswith("builtin:") or Path(spec).is_file()


BUILTINS = {
    "scripted": ScriptedPolicy,
    "random": RandomPolicy,
    "basic-awareness": BasicAwarenessPolicy,
}
SHIPPED = Path(__file__).resolve().parent.parent / "policies"
"""The shipped policies' checkpoints, cards and curves."""


def builtin_names() -> list[str]:
    shipped = sorted(p.stem for p in SHIPPED.glob("*.pt"))
    return [f"builtin:{n}" for n in (*BUILTINS, *shipped)]


def load(policy_spec: str) -> Policy:
    """Resolve ``builtin:NAME`` (hand-written or shipped) or a checkpoint path to a policy."""
    name = policy_spec.removeprefix("builtin:")
    if policy_spec.startswith("builtin:") and name in BUILTINS:
        return BUILTINS[name]()
    return load_checkpoint_policy(checkpoint_file(policy_spec), policy_spec)


def checkpoint_file(policy_spec: str) -> Path:
    """The checkpoint a trained policy's spec names: a shipped ``builtin:NAME`` or a path."""
    if policy_spec.startswith("builtin:"):
        name = policy_spec.removeprefix("builtin:")
        shipped = SHIPPED / f"{name}.pt"
        if name and "/" not in name and shipped.is_file():
            return shipped
        trained = ", ".join(f"builtin:{p.stem}" for p in sorted(SHIPPED.glob("*.pt")))
        if name in BUILTINS:  # written by hand: no weights to start from or to save
            raise ValueError(f"{policy_spec} is written by hand and has no checkpoint: give a trained policy "
                             f"(a checkpoint path or one of {trained})")
        known = ", ".join(builtin_names())
        raise ValueError(f"unknown policy {policy_spec!r}: use a checkpoint path or one of {known}")
    path = Path(policy_spec)
    if policy_spec and path.exists():
        return existing_file(path, "checkpoint file")
    if not path.is_file():
        raise ValueError(
            f"unknown policy {policy_spec!r}: no such checkpoint file; built-ins are {', '.join(builtin_names())}"
        )
    return path
