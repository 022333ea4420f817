"""The deterministic actor of a trained agent in float64, for planning.

The actor is evaluated by a compiled loop (:mod:`nogo.rl.kernels`) that sums each output over its inputs in
order, one observation at a time, so a start gives bit-for-bit the same path alone or in a batch of thousands,
and a closed-loop rollout compiled around the same loop gives the same actions.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np

from nogo.errors import NogoError
from nogo.rl.observation import check_observation

ACTIVATIONS = ("ReLU", "Tanh", "Identity")
"""Activations an actor may use (their codes in :data:`nogo.rl.kernels.ACTIVATION_CODES`, same order)."""


MAX_SEARCH = 1000
"""Most turns a critic or action search compares a step (each costs a critic evaluation)."""


def check_critic_search(turns, name: str = "critic_search") -> int:
    """A critic search (``name``): 0 (the actor alone) or 2 to :data:`MAX_SEARCH` turns (both ends of the range
    among them)."""
    if isinstance(turns, bool) or not isinstance(turns, int) or turns < 0 or turns == 1 or turns > MAX_SEARCH:
        raise NogoError(f"{name} must be 0 (none: the actor alone) or a whole number of turns in [2, {MAX_SEARCH}], "
                        f"got {turns!r}")
    return turns


@dataclass(frozen=True)
class NumpyPolicy:
    """An SB3 actor's deterministic action, a = low + (tanh(mlp(obs)) + 1) / 2 (high - low), in float64; with
    ``critic_search``, the turn its critic values most among the actor's and evenly spread ones."""

    layers: tuple[tuple[np.ndarray, np.ndarray, str], ...]
    """(weight, bias, activation after it) per linear layer."""
    low: float
    high: float
    observation: str = "state"
    """The layout of its input (:data:`nogo.rl.observation.OBSERVATIONS`)."""
    critic: tuple[tuple[np.ndarray, np.ndarray, str], ...] = ()
    """The critic's layers (its first Q network, whose input is [observation, turn scaled to [-1, 1]]); empty
    unless ``critic_search`` is used."""
    critic_search: int = 0
    """Turns evenly spread over the range (both ends among them) at which the critic is evaluated at each step,
    beside the actor's own; the turn of the largest value is taken (ties: the actor's). 0: the actor alone.
    The critic has learnt which of the two ways round a zone, or back from a bound, pays where the actor's
    smooth output is still on the wrong side (:mod:`nogo.rl.action_search` uses the same choice in training)."""

    def __post_init__(self) -> None:
        check_critic_search(self.critic_search)
        if self.critic_search and not self.critic:
            raise NogoError("critic_search needs the agent's critic (read it with NumpyPolicy.from_sb3)")

    @classmethod
    def from_sb3(cls, model, observation: str = "state", critic_search: int = 0) -> NumpyPolicy:
        """Read the actor of a DDPG / TD3 (``actor.mu``) or SAC (``actor.latent_pi`` + ``actor.mu``) model that
        observes in layout ``observation``, and with ``critic_search`` its first Q network; a network of
        another form is a :class:`~nogo.errors.NogoError`."""
        import torch.nn as nn  # heavy and optional: only with a trained agent

        actor = getattr(model, "actor", None)
        if actor is None or not hasattr(actor, "mu"):
            raise NogoError("the agent has no actor network this version can read")
        if hasattr(actor, "latent_pi"):  # SAC: mean of the squashed Gaussian
            modules = [*list(actor.latent_pi), actor.mu, nn.Tanh()]
        else:
            modules = list(actor.mu) if isinstance(actor.mu, nn.Sequential) else [actor.mu]
        layers = _read_layers(modules, "actor")
        if layers[-1][2] != "Tanh":
            raise NogoError("cannot read the agent's actor: it must end in tanh")
        critic = ()
        if check_critic_search(critic_search):
            q = getattr(getattr(model, "critic", None), "q_networks", None)
            extractor = type(getattr(model.critic, "features_extractor", None)).__name__ if q else None
            if not q or extractor != "FlattenExtractor":
                raise NogoError("critic_search: the agent has no critic this version can read (a Q network on "
                                "the flat observation and the turn)")
            critic = _read_layers(list(q[0]), "critic")
            if critic[0][0].shape[1] != layers[0][0].shape[1] + 1 or critic[-1][2] != "Identity":
                raise NogoError("critic_search: the agent's critic does not take [observation, turn] to one value")
        space = model.action_space
        return cls(layers, float(space.low[0]), float(space.high[0]), check_observation(observation), critic,
                   critic_search)

    @property
    def n_inputs(self) -> int:
        return int(self.layers[0][0].shape[1])

    @cached_property
    def packed(self) -> tuple:
        """The networks as the compiled loops take them: the actor's weights transposed to (inputs, outputs),
        contiguous, its biases and activation codes; the same of the critic (the actor's again where there
        is none: not evaluated); the number of searched turns."""
        def pack(layers):
            return (tuple(np.ascontiguousarray(w.T, dtype=np.float64) for w, _, _ in layers),
                    tuple(np.ascontiguousarray(b, dtype=np.float64) for _, b, _ in layers),
                    np.array([ACTIVATIONS.index(a) for _, _, a in layers], dtype=np.int64))

        actor = pack(self.layers)
        return (*actor, *(pack(self.critic) if self.critic_search else actor), self.critic_search)

    def __call__(self, obs: np.ndarray) -> np.ndarray:
        from nogo.rl.kernels import forward_batch  # numba: compiled on first use (cached on disc)

        obs = np.ascontiguousarray(np.atleast_2d(obs), dtype=np.float64)
        return forward_batch(*self.packed, obs, self.low, self.high)


def _read_layers(modules, what: str) -> tuple[tuple[np.ndarray, np.ndarray, str], ...]:
    """(weight, bias, activation) per linear layer of a torch module list with one output."""
    import torch.nn as nn

    layers = []
    for m in modules:
        if isinstance(m, nn.Linear):
            layers.append([m.weight.detach().double().numpy(), m.bias.detach().double().numpy(), "Identity"])
        elif type(m).__name__ in ACTIVATIONS and layers:
            layers[-1][2] = type(m).__name__
        else:
            raise NogoError(f"cannot read the agent's {what}: layer {type(m).__name__} is not supported")
    if not layers:
        raise NogoError(f"cannot read the agent's {what}: it has no linear layer")
    if layers[-1][0].shape[0] != 1:
        raise NogoError(f"the agent's {what} has {layers[-1][0].shape[0]} outputs; a nogo agent's has 1")
    return tuple((w, b, a) for w, b, a in layers)
