"""A fixed-capacity ring buffer of transitions, as a pytree, for one member.

Slots are written in time order, so slot ``i + 1 (mod capacity)`` holds the step after slot
``i`` unless the episode ended at ``i`` (``ended``). ``sample_pairs`` draws first indices
uniformly over the slots that already have a written successor (every slot but the newest),
across the wrap-around, in O(batch) work.
"""

from __future__ import annotations

from typing import Callable, NamedTuple

import chex
import jax
import jax.numpy as jnp
from flax import struct


@struct.dataclass
class Transition:
    """``T_t = (s_t, a_t, r_t, s_{t+1}, d_t)``; leading batch axes are allowed on every field."""

    obs: jax.Array  # [..., obs_size]
    action: jax.Array  # [..., action_size]
    reward: jax.Array  # [...]
    next_obs: jax.Array  # [..., obs_size]
    terminated: jax.Array  # [...] float32 in [0, 1]; multiplies the bootstrap (termination only)


@struct.dataclass
class Buffer:
    data: Transition  # every field has a leading [capacity] axis
    ended: jax.Array  # [capacity] bool: the episode ended (terminated or truncated) at this slot
    position: jax.Array  # int32 slot the next transition goes to
    size: jax.Array  # int32 number of written slots, at most capacity

    @property
    def capacity(self) -> int:
        return self.ended.shape[0]


def init(capacity: int, obs_size: int, action_size: int) -> Buffer:
    zeros = lambda *shape: jnp.zeros((capacity, *shape), jnp.float32)
    data = Transition(obs=zeros(obs_size), action=zeros(action_size), reward=zeros(),
                      next_obs=zeros(obs_size), terminated=zeros())
    return Buffer(data=data, ended=jnp.zeros((capacity,), bool),
                  position=jnp.zeros((), jnp.int32), size=jnp.zeros((), jnp.int32))


def add(buffer: Buffer, transition: Transition, ended: jax.Array, valid: jax.Array,
        write: jax.Array | bool = True) -> Buffer:
    """Writes one unbatched transition; ``valid=False`` writes nothing, and ``write=False``
    leaves the buffer as it was (a member that did not step: no copy of the buffer is made).

    A dropped (non-finite) step still ended its episode, so the newest stored slot is marked
    ``ended`` instead: the first transition of the next episode must not become its successor.
    """
    chex.assert_rank(transition.reward, 0)
    slot = buffer.position
    stored = valid & write
    data = jax.tree.map(lambda column, value: column.at[slot].set(
        jnp.where(stored, value, column[slot])), buffer.data, transition)
    newest = (slot - 1) % buffer.capacity
    marks = buffer.ended.at[slot].set(jnp.where(stored, ended, buffer.ended[slot]))
    marks = marks.at[newest].set(marks[newest] | (write & ~valid & (buffer.size > 0)))
    step = stored.astype(jnp.int32)
    return Buffer(data=data, ended=marks, position=(slot + step) % buffer.capacity,
                  size=jnp.minimum(buffer.size + step, buffer.capacity))


def _gather(buffer: Buffer, index: jax.Array) -> Transition:
    return jax.tree.map(lambda column: column[index], buffer.data)


def sample_pairs(buffer: Buffer, key: jax.Array, batch_size: int,
                 random_pairs: jax.Array | bool = False
                 ) -> tuple[Transition, Transition, jax.Array]:
    """Draws ``(T_t, T_{t+1}, episode_ended_at_t)``, each with a leading [batch_size] axis.

    ``random_pairs`` (the paper's "(R)" ablation) replaces ``T_{t+1}`` by a transition drawn
    uniformly from the whole buffer. Needs ``size >= 2``.
    """
    first_key, random_key = jax.random.split(key)
    oldest = (buffer.position - buffer.size) % buffer.capacity
    offset = jax.random.randint(first_key, (batch_size,), 0, buffer.size - 1)
    first = (oldest + offset) % buffer.capacity
    anywhere = (oldest + jax.random.randint(random_key, (batch_size,), 0, buffer.size))
    second = jnp.where(random_pairs, anywhere % buffer.capacity, (first + 1) % buffer.capacity)
    return _gather(buffer, first), _gather(buffer, second), buffer.ended[first]


class Replay(NamedTuple):
    """The buffer's functions as the trainer calls them (:func:`init`, :func:`add`,
    :func:`sample_pairs`); a benchmark passes another to time a step without one of them."""

    init: Callable = init
    add: Callable = add
    sample_pairs: Callable = sample_pairs
