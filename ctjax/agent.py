"""The interface SAC and TD3 share, so that training, c.t. and evaluation never branch on it.

Every function is pure; keys are arguments. A learning step runs ``update_critic`` once per env
step and ``update_actor`` once every ``policy_delay`` env steps (1 for SAC, 2 for TD3): the
training loop expresses the delay as structure (an inner scan of critic steps, then one actor
step), not as a ``lax.cond`` on a step counter. The steps both learners take alike (polyak,
an optimiser step, the twin critics' regression) are here too.
"""

from __future__ import annotations

from typing import Any, Callable, NamedTuple

import jax
import jax.numpy as jnp
import optax

from ctjax.buffer import Transition

Metrics = dict[str, jax.Array]


class Agent(NamedTuple):
    init: Callable[[jax.Array], Any]  # key -> state
    act: Callable[[Any, jax.Array], jax.Array]  # (state, obs [..., O]) -> deterministic action
    explore: Callable[[Any, jax.Array, jax.Array], jax.Array]  # (state, obs, key) -> action
    update_critic: Callable[[Any, Transition, jax.Array], tuple[Any, Metrics]]
    update_actor: Callable[[Any, Transition, jax.Array], tuple[Any, Metrics]]
    policy_delay: int


def polyak(target: Any, online: Any, tau: float) -> Any:
    """``target <- (1 - tau) target + tau online``, leaf by leaf."""
    return jax.tree.map(lambda t, o: t + tau * (o - t), target, online)


def gradient_step(loss_fn: Callable, params: Any, opt_state: optax.OptState,
                  optimizer: optax.GradientTransformation, *args):
    """One optimiser step on ``loss_fn(params, *args) -> (loss, aux)``."""
    (loss, aux), grads = jax.value_and_grad(loss_fn, has_aux=True)(params, *args)
    updates, opt_state = optimizer.update(grads, opt_state, params)
    return optax.apply_updates(params, updates), opt_state, loss, aux


def critic_update(critic: Any, next_value: Callable, optimizer: optax.GradientTransformation,
                  gamma: float, tau: float) -> Callable:
    """``update_critic`` for twin critics regressing on ``r + gamma (1 - terminated) V(s')``,
    where ``next_value(state, batch, key) -> [B]`` is ``V(s')``, the one part in which SAC and
    TD3 differ: one optimiser step on the summed mean squared TD errors of both critics, then
    the target critics move by polyak."""
    def critic_loss(critic_params, state, batch: Transition, key: jax.Array):
        target = batch.reward + gamma * (1.0 - batch.terminated) * next_value(state, batch, key)
        q = critic.apply(critic_params, batch.obs, batch.action)
        return jnp.mean(jnp.square(q - jax.lax.stop_gradient(target)), axis=1).sum(), jnp.mean(q)

    def update_critic(state, batch: Transition, key: jax.Array):
        params, opt_state, loss, q_mean = gradient_step(
            critic_loss, state.critic, state.critic_opt, optimizer, state, batch, key)
        state = state.replace(critic=params, critic_opt=opt_state,
                              target_critic=polyak(state.target_critic, params, tau))
        return state, {"critic_loss": loss, "q_mean": q_mean}

    return update_critic
