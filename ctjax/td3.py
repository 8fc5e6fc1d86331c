"""Twin Delayed DDPG (Fujimoto et al., 2018, arXiv:1802.09477).

Twin critics, target policy smoothing (noise 0.2 clipped at 0.5), exploration noise 0.1, and
the actor updated every ``policy_delay`` (2) critic steps; lr 1e-3 (the paper's Table II).
Critic targets move by polyak every critic step, the actor's target at every actor step.
"""

from __future__ import annotations

import jax
import jax.numpy as jnp
import optax
from flax import struct

from ctjax.agent import Agent, critic_update, gradient_step, polyak
from ctjax.buffer import Transition
from ctjax.networks import DeterministicActor, TwinCritic


@struct.dataclass
class TD3State:
    actor: dict
    target_actor: dict
    critic: dict
    target_critic: dict
    actor_opt: optax.OptState
    critic_opt: optax.OptState


def make_td3(obs_size: int, action_size: int, hidden: tuple[int, ...], lr: float = 1e-3,
             gamma: float = 0.99, tau: float = 0.005, policy_delay: int = 2,
             target_noise: float = 0.2, noise_clip: float = 0.5,
             explore_noise: float = 0.1) -> Agent:
    actor = DeterministicActor(hidden, action_size)
    critic = TwinCritic(hidden)
    optimizer = optax.adam(lr)

    def init(key: jax.Array) -> TD3State:
        actor_key, critic_key = jax.random.split(key)
        obs, action = jnp.zeros((1, obs_size)), jnp.zeros((1, action_size))
        actor_params = actor.init(actor_key, obs)
        critic_params = critic.init(critic_key, obs, action)
        return TD3State(actor=actor_params, target_actor=actor_params, critic=critic_params,
                        target_critic=critic_params, actor_opt=optimizer.init(actor_params),
                        critic_opt=optimizer.init(critic_params))

    def act(state: TD3State, obs: jax.Array) -> jax.Array:
        return actor.apply(state.actor, obs)

    def explore(state: TD3State, obs: jax.Array, key: jax.Array) -> jax.Array:
        action = act(state, obs)
        noise = explore_noise * jax.random.normal(key, action.shape)
        return jnp.clip(action + noise, -1.0, 1.0)

    def next_value(state: TD3State, batch: Transition, key: jax.Array) -> jax.Array:
        """The value of the target policy's smoothed next action; ``key`` draws the smoothing."""
        next_action = actor.apply(state.target_actor, batch.next_obs)
        noise = jnp.clip(target_noise * jax.random.normal(key, next_action.shape),
                         -noise_clip, noise_clip)
        next_action = jnp.clip(next_action + noise, -1.0, 1.0)
        return critic.apply(state.target_critic, batch.next_obs, next_action).min(axis=0)

    def actor_loss(actor_params, state: TD3State, obs: jax.Array):
        q = critic.apply(state.critic, obs, actor.apply(actor_params, obs))[0]
        return -jnp.mean(q), None

    def update_actor(state: TD3State, batch: Transition, key: jax.Array):
        """Deterministic policy-gradient step on Q1; ``key`` is unused (the step is exact)."""
        del key
        params, opt_state, loss, _ = gradient_step(
            actor_loss, state.actor, state.actor_opt, optimizer, state, batch.obs)
        state = state.replace(actor=params, actor_opt=opt_state,
                              target_actor=polyak(state.target_actor, params, tau))
        return state, {"actor_loss": loss}

    return Agent(init=init, act=act, explore=explore,
                 update_critic=critic_update(critic, next_value, optimizer, gamma, tau),
                 update_actor=update_actor, policy_delay=policy_delay)
