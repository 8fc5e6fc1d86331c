"""Continuous transitions: the paper's Equations 1-5 (numbered as in its LaTeX source), in one place.

Lin et al., "Continuous Transition: Improving Sample Efficiency for Continuous Control Problems
via MixUp", ICRA 2021, with the semantics of the authors' code:

- Eq. 1, mixing: ``T' = M_eps(T_t, T_{t+1}) = T_t + eps (T_{t+1} - T_t)`` on all five fields
  (the paper writes ``eps x_i + (1 - eps) x_j``; under a symmetric Beta both draw the same
  mixtures, and this form makes ``eps = 0`` exactly ``T_t``). ``eps ~ Beta(beta, beta)`` per
  sample, forced to 0 where the episode ended at ``t``; drawn by Joehnk's method without a loop
  (``symmetric_beta``).
- Eq. 2, discriminator: ``f_phi(s, a) -> (s', r)``, trained by MSE on both real transitions.
- Eq. 3, distance: ``d~(T') = mean_k (f(x') - [f(x_t) + eps (f(x_{t+1}) - f(x_t))])_k^2``, with
  ``phi`` after its update; 0 at ``eps`` in {0, 1} whatever ``phi`` is.
- Eqs. 4-5, temperature: minimise ``log(beta) (mean d~ - m)`` with ``d~`` held constant, one
  Adam step, then clip ``beta`` to ``[beta_min, 1]``.
"""

from __future__ import annotations

from typing import Callable, NamedTuple

import chex
import jax
import jax.numpy as jnp
import optax
from flax import struct

from ctjax.buffer import Transition
from ctjax.networks import MLP


@struct.dataclass
class MixingParams:
    """Per-member settings of c.t.; each is an array leaf so members can differ."""

    enabled: jax.Array  # bool: False gives plain SAC/TD3 (eps = 0)
    tolerance: jax.Array  # float32 m
    beta: jax.Array  # float32 initial beta, or the fixed beta when not tuned
    tune_beta: jax.Array  # bool
    random_pairs: jax.Array  # bool: the "(R)" ablation
    uniform_ratio: jax.Array  # bool: the "(U)" ablation, eps ~ U[0, 1]

    @property
    def tunes(self) -> jax.Array:
        return self.enabled & self.tune_beta & ~self.uniform_ratio


@struct.dataclass
class MixingState:
    disc_params: chex.ArrayTree
    disc_opt: optax.OptState
    beta: jax.Array  # float32 scalar
    beta_opt: optax.OptState


class Mixer(NamedTuple):
    """The c.t. stage: ``update(state, first, second, first_ended, params, key)``."""

    init: Callable[[jax.Array, MixingParams], MixingState]
    update: Callable[..., tuple[MixingState, Transition, dict]]


def _lerp(a: jax.Array, b: jax.Array, eps: jax.Array) -> jax.Array:
    """``a + eps (b - a)``, written so that eps = 0 gives ``a`` and eps = 1 gives ``b`` exactly."""
    e = eps.reshape(eps.shape + (1,) * (a.ndim - eps.ndim))
    return (1.0 - e) * a + e * b


def mix(first: Transition, second: Transition, eps: jax.Array) -> Transition:
    """Eq. 1: ``T_t + eps (T_{t+1} - T_t)`` on every field; eps: [B]."""
    return jax.tree.map(lambda a, b: _lerp(a, b, eps), first, second)


JOEHNK_CANDIDATES = 32


def symmetric_beta(key: jax.Array, beta: jax.Array, shape: tuple[int, ...]) -> jax.Array:
    """``Beta(beta, beta)`` draws of ``shape`` for a float32 scalar ``beta`` in (0, 1].

    Joehnk (1964): with ``X = U^(1/beta)``, ``Y = V^(1/beta)``, ``X / (X + Y)`` given
    ``X + Y <= 1`` is ``Beta(beta, beta)``; in logs, ``log X = -E1 / beta`` with ``E ~ Exp(1)``,
    and the ratio is ``sigmoid(log X - log Y)``, finite even for ``beta = 1e-3``. Each draw
    takes the first accepted of ``JOEHNK_CANDIDATES`` candidates side by side instead of
    ``jax.random.beta``'s rejection loops, which under vmap become while loops over the whole
    batch and cost a large part of a step. A candidate is accepted with probability
    ``Gamma(beta + 1)^2 / Gamma(2 beta + 1)``, at least 1/2 for beta <= 1, so all 32 fail with
    probability at most 2^-32 (then the first candidate's ratio is used): the draw is within
    total variation 2^-32 of ``Beta(beta, beta)``, finer than the 2^-24 grid of the float32
    uniforms it is built from.
    """
    log_x, log_y = -jax.random.exponential(key, (2, *shape, JOEHNK_CANDIDATES)) / beta
    accepted = jnp.logaddexp(log_x, log_y) <= 0.0
    first = jnp.argmax(accepted, axis=-1)[..., None]
    ratio = jax.nn.sigmoid(log_x - log_y)
    return jnp.take_along_axis(ratio, first, axis=-1)[..., 0]


def sample_ratio(key: jax.Array, beta: jax.Array, first_ended: jax.Array,
                 params: MixingParams, draw_beta=symmetric_beta) -> jax.Array:
    """``eps ~ Beta(beta, beta)`` (or U[0, 1]) per sample, 0 where the episode ended at t;
    ``draw_beta(key, beta, shape)`` draws the Beta samples."""
    beta_key, uniform_key = jax.random.split(key)
    shape = first_ended.shape
    from_beta = draw_beta(beta_key, beta, shape)
    from_uniform = jax.random.uniform(uniform_key, shape)
    eps = jnp.where(params.uniform_ratio, from_uniform, from_beta)
    return jnp.where(params.enabled & ~first_ended, eps, 0.0)


def _inputs(t: Transition) -> jax.Array:
    return jnp.concatenate([t.obs, t.action], axis=-1)


def _targets(t: Transition) -> jax.Array:
    return jnp.concatenate([t.next_obs, t.reward[..., None]], axis=-1)


def discriminator_loss(apply_fn, disc_params, first: Transition, second: Transition):
    """Eq. 2: MSE of ``f_phi(s, a)`` against ``(s', r)`` on both real transitions of each pair."""
    def mse(t):
        return jnp.mean(jnp.square(apply_fn(disc_params, _inputs(t)) - _targets(t)))
    return mse(first) + mse(second)


def distance(apply_fn, disc_params, first: Transition, second: Transition,
             mixed: Transition, eps: jax.Array) -> jax.Array:
    """Eq. 3: per-sample ``d~`` [B]; exactly 0 where eps is 0 or 1."""
    f_first = apply_fn(disc_params, _inputs(first))
    f_second = apply_fn(disc_params, _inputs(second))
    f_mixed = apply_fn(disc_params, _inputs(mixed))
    return jnp.mean(jnp.square(f_mixed - _lerp(f_first, f_second, eps)), axis=-1)


def temperature_loss(beta: jax.Array, mean_distance: jax.Array, tolerance: jax.Array):
    """Eq. 5: ``log(beta) (E[d~] - m)``; the distance is held constant."""
    return jnp.log(beta) * (jax.lax.stop_gradient(mean_distance) - tolerance)


def tune_temperature(beta: jax.Array, opt_state: optax.OptState, mean_distance: jax.Array,
                     tolerance: jax.Array, optimizer: optax.GradientTransformation,
                     beta_min: float) -> tuple[jax.Array, optax.OptState]:
    """Eqs. 4-5: one optimiser step on the temperature loss, then clip to ``[beta_min, 1]``."""
    grad = jax.grad(temperature_loss)(beta, mean_distance, tolerance)
    updates, opt_state = optimizer.update(grad, opt_state, beta)
    return jnp.clip(optax.apply_updates(beta, updates), beta_min, 1.0), opt_state


def make_mixer(obs_size: int, action_size: int, hidden: tuple[int, ...], disc_lr: float,
               beta_lr: float, beta_min: float, draw_beta=symmetric_beta) -> Mixer:
    """The discriminator and the temperature of Eqs. 2-5 and the mixing of Eq. 1;
    ``draw_beta`` draws eps's Beta samples (:func:`sample_ratio`)."""
    network = MLP(hidden=hidden, out=obs_size + 1)
    disc_opt = optax.adam(disc_lr)
    beta_opt = optax.adam(beta_lr)

    def init(key: jax.Array, params: MixingParams) -> MixingState:
        disc_params = network.init(key, jnp.zeros((1, obs_size + action_size)))
        beta = jnp.asarray(params.beta, jnp.float32)
        return MixingState(disc_params=disc_params, disc_opt=disc_opt.init(disc_params),
                           beta=beta, beta_opt=beta_opt.init(beta))

    def update(state: MixingState, first: Transition, second: Transition,
               first_ended: jax.Array, params: MixingParams, key: jax.Array):
        """Discriminator step, mixing, distance and temperature step; first/second: [B, ...].

        Returns ``(state, mixed batch, metrics)``. The batch is mixed with the beta from before
        this step's temperature update.
        """
        disc_loss, grads = jax.value_and_grad(
            lambda p: discriminator_loss(network.apply, p, first, second))(state.disc_params)
        updates, disc_opt_state = disc_opt.update(grads, state.disc_opt, state.disc_params)
        disc_params = optax.apply_updates(state.disc_params, updates)

        eps = sample_ratio(key, state.beta, first_ended, params, draw_beta)
        mixed = mix(first, second, eps)
        mean_distance = jnp.mean(distance(network.apply, disc_params, first, second, mixed, eps))

        tuned, beta_opt_state = tune_temperature(state.beta, state.beta_opt, mean_distance,
                                                 params.tolerance, beta_opt, beta_min)
        keep = lambda new, old: jnp.where(params.tunes, new, old)
        state = MixingState(disc_params=disc_params, disc_opt=disc_opt_state,
                            beta=keep(tuned, state.beta),
                            beta_opt=jax.tree.map(keep, beta_opt_state, state.beta_opt))
        metrics = {"disc_loss": disc_loss, "distance": mean_distance, "beta": state.beta,
                   "eps_mean": jnp.mean(eps)}
        return state, mixed, metrics

    return Mixer(init=init, update=update)
