"""Policies: anything that maps the 6-D state to one of the nine actions.

``load(SPEC)`` resolves ``builtin:NAME`` or a checkpoint path. A loaded policy
says what it needs: its ``spec``, the ``state`` it reads (the paper's six
values, or seven with the voice cue), the ``world_options`` that give that
state, and whether it has ``memory`` (then it is asked one state at a time and
``reset`` at every episode start). A policy needs only numpy (and torch for
learned ones), never the training package, so a robot laptop can run it.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np

from pepper_mj import pepper
from pepper_mj.actions import BODY_STEP_DEG, HEAD_PITCH_STEP_DEG, HEAD_YAW_STEP_DEG, N_ACTIONS, NO_ACTION, Action
from pepper_mj.observation import FIELDS, VOICE_FIELDS, Observation, offset_angles, theta_bearing_deg
from pepper_mj.task import DEFAULT_TASK, Percept, Pose, TaskConfig, voice_attended
from pepper_mj.threads import single_thread


class Policy:
    """What evaluation, the worlds and the robot loop call, and what a policy declares it needs.

    ``spec`` is what :func:`load` resolves to this policy (a policy made in code has a label there
    that ``load`` does not know, and is evaluated in this process only). ``state`` names the values
    it reads: :data:`~pepper_mj.observation.FIELDS`, or
    :data:`~pepper_mj.observation.VOICE_FIELDS` with the voice cue, which a world gives when made
    with ``**policy.world_options``. A policy with ``memory`` is asked one state at a time and
    ``reset`` at every episode start; one without takes a (N, len(state)) batch in ``act_batch``.
    """

    spec: str = ""
    state: tuple[str, ...] = FIELDS
    memory: bool = True

    @property
    def world_options(self) -> dict[str, Any]:
        """The world options that give this policy its state (``WorldOptions`` fields)."""
        return {"voice_cue": True} if self.state == VOICE_FIELDS else {}

    def reset(self, seed: int | None = None) -> None:
        return None

    def act(self, obs: np.ndarray) -> int:
        raise NotImplementedError

    def act_batch(self, obs: np.ndarray) -> np.ndarray:
        return np.fromiter((self.act(row) for row in np.asarray(obs)), dtype=np.int64, count=len(obs))


def loadable(spec: str) -> bool:
    """``spec`` names a policy :func:`load` can find in another process (a built-in or a file)."""
    return spec.startswith("builtin:") or Path(spec).is_file()


class OwnPose:
    """The head's yaw and pitch as a policy's own commands moved them: the state has neither, but a
    robot knows its joint angles. Pitch is kept within Pepper's joint range; RESET and INTERACT
    (the end of an episode) bring both back to zero."""

    def __init__(self) -> None:
        self.reset()

    def reset(self) -> None:
        self.head_yaw_deg = 0.0
        self.pitch_down_deg = 0.0

    def note(self, action: Action) -> int:
        """Count ``action``'s head step; returns it as the int a world takes."""
        if action is Action.HEAD_LEFT:
            self.head_yaw_deg += HEAD_YAW_STEP_DEG
        elif action is Action.HEAD_RIGHT:
            self.head_yaw_deg -= HEAD_YAW_STEP_DEG
        elif action is Action.LOOK_UP:
            self.pitch_down_deg = max(self.pitch_down_deg - HEAD_PITCH_STEP_DEG, pepper.deg(pepper.HEAD_PITCH_MIN_RAD))
        elif action is Action.LOOK_DOWN:
            self.pitch_down_deg = min(self.pitch_down_deg + HEAD_PITCH_STEP_DEG, pepper.deg(pepper.HEAD_PITCH_MAX_RAD))
        elif action in (Action.RESET, Action.INTERACT):
            self.reset()
        return int(action)

    def can_look_down(self) -> bool:
        return self.pitch_down_deg + HEAD_PITCH_STEP_DEG <= pepper.deg(pepper.HEAD_PITCH_MAX_RAD)

    def can_look_up(self) -> bool:
        return self.pitch_down_deg - HEAD_PITCH_STEP_DEG >= pepper.deg(pepper.HEAD_PITCH_MIN_RAD)


FAR_BODY_LOW_Y = 0.45
"""The oracle raises the view over a far body until the body is this low in it (B_y, down +): the
face, up to 40 deg above the body, is then in view if the camera can resolve it."""
HEAD_FOLLOW_DEG = 60.0
"""How far from the body's front the oracle turns its head after a far body (Eq. 3 ends at 90)."""
SEARCH_DEG = 30.0
"""How far either side of a voice the oracle looks for a caller it cannot see."""


class ScriptedPolicy(Policy):
    """The oracle: the paper's rules written by hand (Sections III.C-D), and the who-to-greet rule.

    A voice (the 7-D state's cue) from where no face in view is: turn the body
    to it first, for a caller comes before the people in view; once it faces
    the voice (or a face within 15 deg of it), it stays with whom it found;
    facing a voice with nobody in view, it looks 30 deg either side of it first.
    Face seen: centre it, the larger normalised error first, turning the body
    while the horizontal error exceeds half a body step (so the face ends up in
    front of the body, where the sonar looks) and the head for the rest; once
    centred, interact if the sonar says close, else keep watching.
    Body only: beyond the interaction range, centre the body across the view, raise the view over
    it and watch (a face that does not come into view then is too small to find); within it, look
    up for the face, as far as the head goes.
    Sound only: turn the body to face it; if
    nobody is there, return (a noisy bearing can be 15 deg off, so it turns
    all the way rather than stopping at Eq. 4's 15 deg).
    Nothing seen or heard but something within interaction range on the sonar
    (beyond the paper: a child at the tablet is below the view): look down, as
    far as the head goes, then wait. Nothing at all: look level and ahead again (someone looked at
    may have walked on), then wait.
    The head's yaw and pitch come from its own commands (:class:`OwnPose`).
    In the paper's 6-D state there is no voice cue, and the oracle is the
    paper's.
    """

    spec = "builtin:scripted"
    state = VOICE_FIELDS

    def __init__(self, task: TaskConfig = DEFAULT_TASK) -> None:
        self.task = task
        self.pose = OwnPose()
        self.caller_reached = False
        self.search_phase = 0

    def reset(self, seed: int | None = None) -> None:
        self.pose.reset()
        self.caller_reached = False
        self.search_phase = 0

    def _search(self, voice_deg: float) -> Action:
        """Facing a voice with nobody in view: the localiser may be 20-40 deg off, so look
        ``SEARCH_DEG`` to the left of it, then to the right, before giving up on it."""
        if self.search_phase == 0 and voice_deg > -SEARCH_DEG:
            return Action.BODY_LEFT
        self.search_phase = max(self.search_phase, 1)
        if voice_deg < SEARCH_DEG:
            return Action.BODY_RIGHT
        self.search_phase = 2
        return Action.BODY_LEFT  # back towards the voice; the sound rule then returns

    def act(self, obs: np.ndarray) -> int:
        return self.pose.note(self._decide(Observation(*(float(v) for v in obs))))

    def _decide(self, state: Observation) -> Action:
        fx, fy, d = state.fx, state.fy, state.d
        if state.voice_heard and not self.caller_reached:
            # turn to the voice until it is attended, then stay with whom it found: a localiser
            # 20-40 deg off would otherwise pull the body back and forth across the caller
            if voice_attended(Percept(state, Pose(head_yaw=self.pose.head_yaw_deg))):
                self.caller_reached = True
            else:
                return Action.BODY_LEFT if theta_bearing_deg(state.theta) > 0 else Action.BODY_RIGHT
        if state.voice_heard and not (state.face_seen or state.body_seen) and self.search_phase < 2:
            return self._search(theta_bearing_deg(state.theta))
        if state.face_seen:
            if math.hypot(fx, fy) < self.task.centred_threshold:
                return Action.INTERACT if d <= self.task.interaction_distance else Action.WAIT
            if abs(fx) >= abs(fy):
                return self._turn_towards(offset_angles(fx, fy)[0])
            return Action.LOOK_UP if fy < 0 else Action.LOOK_DOWN
        if state.body_seen and d > self.task.interaction_distance:
            # far: centre the body across the view (with the head: people stop in front of the body,
            # walkers pass) and raise the view over it for the face; a face that does not come into
            # view then is too small for the camera to resolve (docs/camera.md) or turned away: watch
            if abs(state.bx) >= self.task.centred_threshold / 2:
                return self._head_towards(offset_angles(state.bx, state.by)[0])
            if state.by < FAR_BODY_LOW_Y and self.pose.can_look_up():
                return Action.LOOK_UP
            return Action.WAIT
        if state.body_seen and self.pose.can_look_up():  # (a back shows no face, however high it looks)
            return Action.LOOK_UP
        if state.sound_heard:
            bearing = theta_bearing_deg(state.theta)
            if abs(bearing) > BODY_STEP_DEG / 2:  # face the sound squarely before giving up on it
                return Action.BODY_LEFT if bearing > 0 else Action.BODY_RIGHT
            return Action.RESET
        if d <= self.task.interaction_distance and self.pose.pitch_down_deg >= 0 and self.pose.can_look_down():
            return Action.LOOK_DOWN  # from level or below: someone small may be under the view
        if self.pose.pitch_down_deg < 0:  # someone looked up at and gone: look level again
            return Action.LOOK_DOWN
        if abs(self.pose.head_yaw_deg) >= HEAD_YAW_STEP_DEG:  # a walker followed out of view: look ahead again
            return self._head_towards(-self.pose.head_yaw_deg)
        return Action.WAIT

    def _head_towards(self, bearing_deg: float) -> Action:
        """A head step towards ``bearing_deg``, or the body's beyond ``HEAD_FOLLOW_DEG`` of the front."""
        left = bearing_deg > 0
        head = self.pose.head_yaw_deg + (HEAD_YAW_STEP_DEG if left else -HEAD_YAW_STEP_DEG)
        if abs(head) <= HEAD_FOLLOW_DEG:
            return Action.HEAD_LEFT if left else Action.HEAD_RIGHT
        return Action.BODY_LEFT if left else Action.BODY_RIGHT

    @staticmethod
    def _turn_towards(bearing_deg: float) -> Action:
        """Body for coarse turns, head for the last few degrees."""
        if abs(bearing_deg) > BODY_STEP_DEG / 2:
            return Action.BODY_LEFT if bearing_deg > 0 else Action.BODY_RIGHT
        return Action.HEAD_LEFT if bearing_deg > 0 else Action.HEAD_RIGHT


class RandomPolicy(Policy):
    """Uniform over the nine actions; seeded per episode by ``reset``."""

    spec = "builtin:random"

    def __init__(self, seed: int | None = None) -> None:
        self._rng = np.random.default_rng(seed)

    def reset(self, seed: int | None = None) -> None:
        if seed is not None:
            self._rng = np.random.default_rng(seed)

    def act(self, obs: np.ndarray) -> int:
        return int(self._rng.integers(N_ACTIONS))


class DQNPolicy(Policy):
    """Greedy actions of a Q-network (or the mean Q of an ensemble), computed with numpy on
    views of the weights.

    The views share memory with the torch parameters, so a trainer's in-place
    updates are seen at once, and one state costs a few microseconds instead of
    a torch module call. A network that reads its last action (``QNetwork.last_action``) makes
    the policy one with memory: it is asked one state at a time and ``reset`` at every episode
    start, like the hand-written ones.
    """

    def __init__(self, nets, spec: str = "dqn") -> None:
        from pepper_mj.mlp import forward
        from pepper_mj.qnetwork import numpy_params

        self._forward = forward
        self.nets = list(nets) if isinstance(nets, (list, tuple)) else [nets]
        self.spec = spec
        if len({(net.inputs, net.last_action, net.last_move) for net in self.nets}) != 1:
            raise ValueError("an ensemble's members must read the same state (and all or none the last action, "
                             "remembered alike)")
        self.state = VOICE_FIELDS if self.nets[0].voice_cue else FIELDS
        self.memory = self.nets[0].last_action
        """The policy reads its own last action, so it is asked one state at a time."""
        self._inputs = self.nets[0].inputs
        # members that read the state alike share one input per call (an ensemble's usually do)
        self._inputs_of = {}
        for net in self.nets:
            self._inputs_of.setdefault((net.range_input, net.centred_input), net.network_input)
        self._members = [(numpy_params(n), n.activation, n.dueling, (n.range_input, n.centred_input))
                         for n in self.nets]
        self._last = NO_ACTION

    def reset(self, seed: int | None = None) -> None:
        self._last = NO_ACTION

    def q_values(self, obs: np.ndarray, last_actions: np.ndarray | None = None) -> np.ndarray:
        """Q(s, .) for a (N, 6) batch, (N, 7) with the voice cue (averaged over an ensemble's members);
        a policy with memory also takes each row's previous action (-1: none yet)."""
        x = np.asarray(obs, dtype=np.float32).reshape(-1, self._inputs)
        inputs = {key: network_input(x, last_actions) for key, network_input in self._inputs_of.items()}
        if len(self._members) == 1:
            params, activation, dueling, key = self._members[0]
            return self._forward(params, activation, dueling, inputs[key])
        total = sum(self._forward(params, act, duel, inputs[key]) for params, act, duel, key in self._members)
        return total / len(self._members)

    def act(self, obs: np.ndarray) -> int:
        last = np.array([self._last]) if self.memory else None
        action = int(np.argmax(self.q_values(obs, last)[0]))
        self._last = self.nets[0].remember(self._last, action)
        return action

    def act_batch(self, obs: np.ndarray) -> np.ndarray:
        if self.memory:
            raise TypeError(f"{self.spec} remembers its last action: ask it one state at a time (act)")
        return np.argmax(self.q_values(obs), axis=1)


class BasicAwarenessPolicy(Policy):
    """What Pepper does by itself: NAOqi ALBasicAwareness's documented behaviour, in our actions.

    Stimuli in priority order people > sound (there is no touch or movement in
    the state). A sound is *looked at*: the head turns towards it (1 deg a
    step, the way ALBasicAwareness moves the head first), and the base rotates
    only for what lies beyond the head's reach. A person found is *tracked* in
    BodyRotation mode: the base turns to bring the head back to the front
    while the head keeps the face centred. The person is *engaged* (greeted)
    once tracked and inside engagement zone 1 (1.5 m, d <= 0.5); a person
    further away is watched. Nobody at the stimulus: go back (RESET).
    The head's yaw is not in the state, so the controller counts its own
    head and base steps, as ALBasicAwareness knows its joint angles.
    """

    spec = "builtin:basic-awareness"

    def __init__(self, task: TaskConfig = DEFAULT_TASK) -> None:
        self.task = task
        self.pose = OwnPose()

    @property
    def head_yaw(self) -> float:
        return self.pose.head_yaw_deg

    def reset(self, seed: int | None = None) -> None:
        self.pose.reset()

    def _do(self, action: Action) -> int:
        return self.pose.note(action)

    def _look(self, left: bool) -> int:
        """Turn the head one step, or the base where the head has reached its limit."""
        step = HEAD_YAW_STEP_DEG if left else -HEAD_YAW_STEP_DEG
        if abs(self.head_yaw + step) <= self.task.head_yaw_limit_deg:
            return self._do(Action.HEAD_LEFT if left else Action.HEAD_RIGHT)
        return self._do(Action.BODY_LEFT if left else Action.BODY_RIGHT)

    def act(self, obs: np.ndarray) -> int:
        state = Observation(*(float(v) for v in obs))
        fx, fy, d = state.fx, state.fy, state.d
        if state.face_seen:  # a person: track and engage
            error_x = offset_angles(fx, fy)[0]  # face bearing from the view centre, left +
            if abs(self.head_yaw) > BODY_STEP_DEG / 2 and abs(error_x) < 2.0:
                # BodyRotation: turn the base towards where the head looks; the face then moves
                # across the view and the head follows it on the next steps
                return self._do(Action.BODY_LEFT if self.head_yaw > 0 else Action.BODY_RIGHT)
            if abs(error_x) >= 1.0:
                return self._look(left=error_x > 0)
            if math.hypot(fx, fy) >= self.task.centred_threshold:
                return self._do(Action.LOOK_UP if fy < 0 else Action.LOOK_DOWN)
            return self._do(Action.INTERACT if d <= self.task.interaction_distance else Action.WAIT)
        if state.body_seen:  # a body: look up at where the face must be
            return self._do(Action.LOOK_UP)
        if state.sound_heard:  # a sound: look at it, head first
            gaze_error = theta_bearing_deg(state.theta) - self.head_yaw
            if abs(gaze_error) > 2.0:
                return self._look(left=gaze_error > 0)
            return self._do(Action.RESET)  # looked at the source: nobody there, go back
        return self._do(Action.WAIT)


BUILTINS = {
    "scripted": ScriptedPolicy,
    "random": RandomPolicy,
    "basic-awareness": BasicAwarenessPolicy,
}
SHIPPED = Path(__file__).resolve().parent / "policies"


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
        known = ", ".join(builtin_names())
        raise ValueError(f"unknown policy {policy_spec!r}: use a checkpoint path or one of {known}")
    path = Path(policy_spec)
    if not path.is_file():
        raise ValueError(
            f"unknown policy {policy_spec!r}: no such checkpoint file; built-ins are {', '.join(builtin_names())}"
        )
    return path


def load_checkpoint_policy(path: Path, name: str) -> DQNPolicy:
    """A greedy policy from a checkpoint file (loaded with ``weights_only=True``)."""
    from pepper_mj.qnetwork import networks_from_checkpoint

    single_thread()
    nets, _ = networks_from_checkpoint(path)
    return DQNPolicy(nets, name)
