"""Soft Actor-Critic with automatic entropy tuning (Haarnoja et al., 2018, arXiv:1812.05905).

Twin critics with target networks (polyak every critic step), a tanh-Gaussian policy and a
learned temperature ``alpha`` with target entropy ``-|A|``, as in the paper's Table II.
"""

from __future__ import annotations

import jax
import jax.numpy as jnp
import optax
from flax import struct

from ctjax.agent import Agent, critic_update, gradient_step
from ctjax.buffer import Transition
from ctjax.networks import TanhGaussianActor, TwinCritic, tanh_gaussian_mode


@struct.dataclass
class SACState:
    actor: dict
    critic: dict
    target_critic: dict
    log_alpha: jax.Array
    actor_opt: optax.OptState
    critic_opt: optax.OptState
    alpha_opt: optax.OptState


def make_sac(obs_size: int, action_size: int, hidden: tuple[int, ...], lr: float = 3e-4,
             gamma: float = 0.99, tau: float = 0.005, init_alpha: float = 1.0) -> Agent:
    actor = TanhGaussianActor(hidden, action_size)
    critic = TwinCritic(hidden)
    optimizer = optax.adam(lr)
    target_entropy = -float(action_size)

    def init(key: jax.Array) -> SACState:
        actor_key, critic_key = jax.random.split(key)
        obs, action = jnp.zeros((1, obs_size)), jnp.zeros((1, action_size))
        actor_params = actor.init(actor_key, obs)
        critic_params = critic.init(critic_key, obs, action)
        log_alpha = jnp.log(jnp.asarray(init_alpha, jnp.float32))
        return SACState(actor=actor_params, critic=critic_params, target_critic=critic_params,
                        log_alpha=log_alpha, actor_opt=optimizer.init(actor_params),
                        critic_opt=optimizer.init(critic_params),
                        alpha_opt=optimizer.init(log_alpha))

    def act(state: SACState, obs: jax.Array) -> jax.Array:
        return tanh_gaussian_mode(actor.apply(state.actor, obs))

    def explore(state: SACState, obs: jax.Array, key: jax.Array) -> jax.Array:
        return actor.apply(state.actor, obs).sample(seed=key)

    def next_value(state: SACState, batch: Transition, key: jax.Array) -> jax.Array:
        """The next state's soft value; ``key`` draws the next-state actions."""
        next_action, next_log_prob = actor.apply(state.actor, batch.next_obs).sample_and_log_prob(
            seed=key)
        next_q = critic.apply(state.target_critic, batch.next_obs, next_action).min(axis=0)
        return next_q - jnp.exp(state.log_alpha) * next_log_prob

    def actor_loss(actor_params, state: SACState, obs: jax.Array, key: jax.Array):
        action, log_prob = actor.apply(actor_params, obs).sample_and_log_prob(seed=key)
        q = critic.apply(state.critic, obs, action).min(axis=0)
        return jnp.mean(jnp.exp(state.log_alpha) * log_prob - q), log_prob

    def alpha_loss(log_alpha, log_prob):
        return -jnp.mean(log_alpha * jax.lax.stop_gradient(log_prob + target_entropy)), None

    def update_actor(state: SACState, batch: Transition, key: jax.Array):
        """Policy step, then temperature step on the same samples; ``key`` draws the actions."""
        actor_params, actor_opt, loss, log_prob = gradient_step(
            actor_loss, state.actor, state.actor_opt, optimizer, state, batch.obs, key)
        log_alpha, alpha_opt, temp_loss, _ = gradient_step(
            alpha_loss, state.log_alpha, state.alpha_opt, optimizer, log_prob)
        state = state.replace(actor=actor_params, actor_opt=actor_opt, log_alpha=log_alpha,
                              alpha_opt=alpha_opt)
        return state, {"actor_loss": loss, "alpha_loss": temp_loss,
                       "alpha": jnp.exp(log_alpha), "entropy": -jnp.mean(log_prob)}

    return Agent(init=init, act=act, explore=explore,
                 update_critic=critic_update(critic, next_value, optimizer, gamma, tau),
                 update_actor=update_actor, policy_delay=1)
