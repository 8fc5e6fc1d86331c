"""Deterministic-policy evaluation: N episodes run side by side, masked once each is done."""

from __future__ import annotations

from typing import Any, Callable

import jax
import jax.numpy as jnp

from ctjax.tasks.interface import Env


def make_evaluate(env: Env, act: Callable[[Any, jax.Array], jax.Array], episodes: int):
    """Returns ``evaluate(agent_state, key) -> (returns [episodes], overflow)`` for one member,
    ``overflow`` counting the steps of every episode whose physics overflowed.

    Runs until every episode has ended (or the time limit), so early falls end it early.
    Episodes are not reset: an ended one keeps stepping, masked, until the others end.
    """
    def evaluate(agent_state: Any, key: jax.Array) -> jax.Array:
        states = jax.vmap(env.reset)(jax.random.split(key, episodes))

        def running(carry):
            _, _, done, t = carry
            return (t < env.episode_length) & ~jnp.all(done)

        def advance(carry):
            states, returns, done, t = carry
            actions = act(agent_state, states.obs)
            states, out = jax.vmap(env.advance)(states, actions)
            returns = returns + jnp.where(done, 0.0, out.reward)
            return states, returns, done | out.ended, t + 1

        init = (states, jnp.zeros(episodes), jnp.zeros(episodes, bool), jnp.zeros((), jnp.int32))
        states, returns, _, _ = jax.lax.while_loop(running, advance, init)
        return returns, states.overflow.sum()

    return evaluate
