"""Networks shared by the learners and the discriminator (paper Table II: ReLU MLPs).

All modules take batched inputs ``[B, features]`` (or a single ``[features]`` vector).
"""

from __future__ import annotations

import distrax
import flax.linen as nn
import jax
import jax.numpy as jnp

LOG_STD_MIN, LOG_STD_MAX = -20.0, 2.0


class MLP(nn.Module):
    hidden: tuple[int, ...]
    out: int

    @nn.compact
    def __call__(self, x: jax.Array) -> jax.Array:
        for width in self.hidden:
            x = nn.relu(nn.Dense(width)(x))
        return nn.Dense(self.out)(x)


class TanhGaussianActor(nn.Module):
    """SAC's policy: a diagonal Gaussian squashed by tanh (distrax), actions in [-1, 1]."""

    hidden: tuple[int, ...]
    action_size: int

    @nn.compact
    def __call__(self, obs: jax.Array) -> distrax.Distribution:
        mean, log_std = jnp.split(MLP(self.hidden, 2 * self.action_size)(obs), 2, axis=-1)
        log_std = jnp.clip(log_std, LOG_STD_MIN, LOG_STD_MAX)
        base = distrax.MultivariateNormalDiag(mean, jnp.exp(log_std))
        return distrax.Transformed(base, distrax.Block(distrax.Tanh(), ndims=1))


def tanh_gaussian_mode(distribution: distrax.Transformed) -> jax.Array:
    """The deterministic action ``tanh(mean)`` used for evaluation."""
    return jnp.tanh(distribution.distribution.mean())


class DeterministicActor(nn.Module):
    """TD3's policy: ``tanh(MLP(obs))``."""

    hidden: tuple[int, ...]
    action_size: int

    @nn.compact
    def __call__(self, obs: jax.Array) -> jax.Array:
        return jnp.tanh(MLP(self.hidden, self.action_size)(obs))


class TwinCritic(nn.Module):
    """Two independent Q-functions; returns ``[2, B]``."""

    hidden: tuple[int, ...]

    @nn.compact
    def __call__(self, obs: jax.Array, action: jax.Array) -> jax.Array:
        x = jnp.concatenate([obs, action], axis=-1)
        return jnp.stack([MLP(self.hidden, 1)(x)[..., 0] for _ in range(2)])
