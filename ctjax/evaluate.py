"""Deterministic-policy evaluation: N episodes run side by side, masked once each is done."""

from __future__ import annotations

from typing import Any, Callable

import jax
import jax.numpy as jnp

from ctjax.envs import Env


def make_evaluate(env: Env, act: Callable[[Any, jax.Array], jax.Array], episodes: int):
    """Returns ``evaluate(agent_state, key) -> returns [episodes]`` for one member.

    Runs until every episode has ended (or the time limit), so early falls end it early.
    """
    def evaluate(agent_state: Any, key: jax.Array) -> jax.Array:
        reset_key, step_key = jax.random.split(key)
        states = jax.vmap(env.reset)(jax.random.split(reset_key, episodes))

        def running(carry):
            _, _, done, t = carry
            return (t < env.episode_length) & ~jnp.all(done)

        def advance(carry):
            states, returns, done, t = carry
            actions = act(agent_state, states.obs)
            keys = jax.random.split(jax.random.fold_in(step_key, t), episodes)
            states, out = jax.vmap(env.step)(states, actions, keys)
            returns = returns + jnp.where(done, 0.0, out.reward)
            return states, returns, done | out.ended, t + 1

        init = (states, jnp.zeros(episodes), jnp.zeros(episodes, bool), jnp.zeros((), jnp.int32))
        _, returns, _, _ = jax.lax.while_loop(running, advance, init)
        return returns

    return evaluate
