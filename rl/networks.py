"""Actor and critic networks for goal-conditioned DDPG.

Both networks are universal value function approximators (reference, section 2.5.1): the goal is
concatenated with the (normalised) observation, so one network serves every goal. The actor maps
``(observation, goal)`` to an action in ``[-1, 1]^action_dim`` through a ``tanh``; the critic maps
``(observation, goal, action)`` to one Q value (reference, section 2.4.2).
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import torch
from torch import nn


def mlp(in_dim: int, out_dim: int, hidden_sizes: Sequence[int]) -> nn.Sequential:
    """A ReLU multilayer perceptron with a linear output layer.

    Args:
        in_dim: input features.
        out_dim: output features.
        hidden_sizes: width of each hidden layer, e.g. ``(256, 256)``; empty for a linear map.
    """
    layers: list[nn.Module] = []
    last = in_dim
    for width in hidden_sizes:
        layers += [nn.Linear(last, width), nn.ReLU()]
        last = width
    layers.append(nn.Linear(last, out_dim))
    return nn.Sequential(*layers)


def init_linear_layers(module: nn.Module, generator: torch.Generator | None) -> None:
    """Re-initialise every ``nn.Linear`` of a module from an injected generator.

    Uses the same distribution as PyTorch's default (uniform in ``+-1/sqrt(fan_in)`` for weights
    and biases) but draws from ``generator``, so that network initialisation does not depend on
    torch's global random state.
    """
    with torch.no_grad():
        for layer in module.modules():
            if isinstance(layer, nn.Linear):
                bound = 1.0 / math.sqrt(layer.in_features)
                nn.init.uniform_(layer.weight, -bound, bound, generator=generator)
                if layer.bias is not None:
                    nn.init.uniform_(layer.bias, -bound, bound, generator=generator)


class Actor(nn.Module):
    """Deterministic policy ``mu(s, g)`` with a ``tanh``-bounded output.

    Args:
        obs_dim: observation features.
        goal_dim: goal features.
        action_dim: action components; outputs lie in ``[-1, 1]``.
        hidden_sizes: hidden layer widths.
    """

    def __init__(
        self, obs_dim: int, goal_dim: int, action_dim: int, hidden_sizes: Sequence[int] = (256, 256)
    ) -> None:
        super().__init__()
        self.net = mlp(obs_dim + goal_dim, action_dim, hidden_sizes)

    def forward(self, obs: torch.Tensor, goal: torch.Tensor) -> torch.Tensor:
        """Actions ``(B, action_dim)`` in ``[-1, 1]``.

        Args:
            obs: normalised observations ``(B, obs_dim)``.
            goal: normalised goals ``(B, goal_dim)``.
        """
        return torch.tanh(self.net(torch.cat([obs, goal], dim=-1)))


class Critic(nn.Module):
    """Action value ``Q(s, g, a)``.

    Args:
        obs_dim: observation features.
        goal_dim: goal features.
        action_dim: action components.
        hidden_sizes: hidden layer widths.
    """

    def __init__(
        self, obs_dim: int, goal_dim: int, action_dim: int, hidden_sizes: Sequence[int] = (256, 256)
    ) -> None:
        super().__init__()
        self.net = mlp(obs_dim + goal_dim + action_dim, 1, hidden_sizes)

    def forward(self, obs: torch.Tensor, goal: torch.Tensor, action: torch.Tensor) -> torch.Tensor:
        """Q values of shape ``(B,)``."""
        return self.net(torch.cat([obs, goal, action], dim=-1)).squeeze(-1)
