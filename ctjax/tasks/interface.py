"""The interface every task gives the trainer: an :class:`Env` of pure ``reset``, ``advance``
and ``step`` functions on an :class:`EnvState`, and the rules both families share.

- termination (the body fell) and truncation (the time limit ran out) are kept apart;
- the true last observation of an episode is returned as ``next_obs``; the reset observation
  that follows it is nobody's successor;
- every episode end is followed by a fresh reset drawn with the key passed to ``step``;
- a non-finite physics state ends the episode, is counted, and is flagged ``finite=False`` so
  that the caller keeps it out of the replay buffer;
- a step whose physics ran out of MuJoCo Warp's fixed contact or constraint room
  (:mod:`ctjax.tasks.physics`) is counted.
"""

from __future__ import annotations

from typing import Any, Callable, NamedTuple

import jax
import jax.numpy as jnp
from flax import struct


@struct.dataclass
class EnvState:
    physics: Any  # the env's persistent state: ``Physics`` for the MJX tasks
    obs: jax.Array  # [obs_size] float32
    t: jax.Array  # int32 steps taken in this episode
    episode_return: jax.Array  # float32 return so far in this episode
    nonfinite: jax.Array  # int32 episodes ended by a non-finite physics state, ever
    overflow: jax.Array  # int32 steps whose physics dropped contacts or constraints, ever


@struct.dataclass
class StepOutput:
    next_obs: jax.Array  # [obs_size] the true s_{t+1}, also at an episode's last step
    reward: jax.Array  # float32
    terminated: jax.Array  # bool: the body fell (bootstrap mask)
    truncated: jax.Array  # bool: the time limit ran out (or the physics went non-finite)
    finite: jax.Array  # bool: False drops this transition from the buffer
    episode_return: jax.Array  # float32 return of the episode that ended here, else 0

    @property
    def ended(self) -> jax.Array:
        return self.terminated | self.truncated


class Env(NamedTuple):
    name: str
    obs_size: int
    action_size: int
    episode_length: int
    reset: Callable[[jax.Array], EnvState]  # key -> state
    advance: Callable[[EnvState, jax.Array], tuple[EnvState, StepOutput]]  # no reset
    step: Callable[[EnvState, jax.Array, jax.Array], tuple[EnvState, StepOutput]]  # resets


def all_finite(*trees) -> jax.Array:
    """True when every leaf of every tree is finite (a scalar bool)."""
    leaves = jax.tree.leaves(trees)
    return jnp.all(jnp.stack([jnp.all(jnp.isfinite(leaf)) for leaf in leaves]))


def initial_state(physics: Any, obs: jax.Array) -> EnvState:
    """The state at an episode's start: no steps, no return, nothing counted yet."""
    zero = jnp.zeros((), jnp.int32)
    return EnvState(physics=physics, obs=obs, t=zero, episode_return=jnp.zeros(()),
                    nonfinite=zero, overflow=zero)


def finish_step(state: EnvState, physics: Any, obs: jax.Array, reward: jax.Array,
                terminated: jax.Array, finite: jax.Array, overflow: jax.Array,
                episode_length: int) -> tuple[EnvState, StepOutput]:
    """One step's next state and output from the task's raw ``obs``, ``reward`` and
    ``terminated``: a non-finite step (``finite`` False) gives zeros, is counted and ends the
    episode as a truncation, as the time limit does; a step that ``overflow``ed is counted."""
    reward = jnp.where(finite, reward, 0.0)
    next_obs = jnp.where(finite, obs, 0.0)
    terminated = finite & terminated
    truncated = ~terminated & ((state.t + 1 >= episode_length) | ~finite)
    episode_return = state.episode_return + reward
    ended = terminated | truncated
    next_state = EnvState(physics=physics, obs=next_obs, t=state.t + 1,
                          episode_return=episode_return,
                          nonfinite=state.nonfinite + (~finite).astype(jnp.int32),
                          overflow=state.overflow + jnp.any(overflow).astype(jnp.int32))
    output = StepOutput(next_obs=next_obs, reward=reward, terminated=terminated,
                        truncated=truncated, finite=finite,
                        episode_return=jnp.where(ended, episode_return, 0.0))
    return next_state, output


def autoreset(reset: Callable[[jax.Array], EnvState],
              advance: Callable[[EnvState, jax.Array], tuple[EnvState, StepOutput]]):
    """``step(state, action, key)``: ``advance``, then a fresh reset seeded by ``key`` wherever
    the episode ended. The counters carry over the reset."""
    def step(state: EnvState, action: jax.Array, key: jax.Array) -> tuple[EnvState, StepOutput]:
        stepped, output = advance(state, action)
        fresh = reset(key).replace(nonfinite=stepped.nonfinite, overflow=stepped.overflow)
        next_state = jax.tree.map(lambda new, old: jnp.where(output.ended, new, old),
                                  fresh, stepped)
        return next_state, output
    return step
