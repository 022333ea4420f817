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


@dataclass(frozen=True)
class NumpyPolicy:
    """An SB3 actor's deterministic action, a = low + (tanh(mlp(obs)) + 1) / 2 (high - low), in float64."""

    layers: tuple[tuple[np.ndarray, np.ndarray, str], ...]
    """(weight, bias, activation after it) per linear layer."""
    low: float
    high: float
    observation: str = "state"
    """The layout of its input (:data:`nogo.rl.observation.OBSERVATIONS`)."""

    @classmethod
    def from_sb3(cls, model, observation: str = "state") -> NumpyPolicy:
        """Read the actor of a DDPG / TD3 (``actor.mu``) or SAC (``actor.latent_pi`` + ``actor.mu``) model that
        observes in layout ``observation``; an actor of another form is a :class:`~nogo.errors.NogoError`."""
        import torch.nn as nn  # heavy and optional: only with a trained agent

        actor = getattr(model, "actor", None)
        if actor is None or not hasattr(actor, "mu"):
            raise NogoError("the agent has no actor network this version can read")
        if hasattr(actor, "latent_pi"):  # SAC: mean of the squashed Gaussian
            modules = list(actor.latent_pi) + [actor.mu, nn.Tanh()]
        else:
            modules = list(actor.mu) if isinstance(actor.mu, nn.Sequential) else [actor.mu]
        layers = []
        for m in modules:
            if isinstance(m, nn.Linear):
                layers.append([m.weight.detach().double().numpy(), m.bias.detach().double().numpy(), "Identity"])
            elif type(m).__name__ in ACTIVATIONS and layers:
                layers[-1][2] = type(m).__name__
            else:
                raise NogoError(f"cannot read the agent's actor: layer {type(m).__name__} is not supported")
        if not layers or layers[-1][2] != "Tanh":
            raise NogoError("cannot read the agent's actor: it must end in tanh")
        if layers[-1][0].shape[0] != 1:
            raise NogoError(f"the agent's actor has {layers[-1][0].shape[0]} outputs; a nogo agent has 1")
        space = model.action_space
        return cls(tuple((w, b, a) for w, b, a in layers), float(space.low[0]), float(space.high[0]),
                   check_observation(observation))

    @property
    def n_inputs(self) -> int:
        return int(self.layers[0][0].shape[1])

    @cached_property
    def packed(self) -> tuple[tuple[np.ndarray, ...], tuple[np.ndarray, ...], np.ndarray]:
        """The layers as the compiled loops take them: weights transposed to (inputs, outputs), contiguous;
        biases; activation codes."""
        weights = tuple(np.ascontiguousarray(w.T, dtype=np.float64) for w, _, _ in self.layers)
        biases = tuple(np.ascontiguousarray(b, dtype=np.float64) for _, b, _ in self.layers)
        return weights, biases, np.array([ACTIVATIONS.index(a) for _, _, a in self.layers], dtype=np.int64)

    def __call__(self, obs: np.ndarray) -> np.ndarray:
        from nogo.rl.kernels import forward_batch  # numba: compiled on first use (cached on disc)

        weights, biases, acts = self.packed
        obs = np.ascontiguousarray(np.atleast_2d(obs), dtype=np.float64)
        return forward_batch(weights, biases, acts, obs, self.low, self.high)
