"""The tasks behind ``env=``, in two families with one interface (:class:`Env`,
:mod:`ctjax.tasks.interface`): Brax's MJX ports (``hopper``, ``walker``, ``ant``, ``cheetah``;
:mod:`ctjax.tasks.brax_mjx`) and Gymnasium's v4 tasks on MJX (``gym/hopper`` and so on;
:mod:`ctjax.tasks.gym`, which needs the ``gym`` extra). Either steps under MJX's JAX or Warp
physics (:mod:`ctjax.tasks.physics`)."""

from __future__ import annotations

from typing import TYPE_CHECKING

if TYPE_CHECKING:  # the config imports this package's settings without JAX
    from ctjax.tasks.interface import Env

GYM_PREFIX = "gym/"


def make_env(name: str, iterations: int | None = None, ls_iterations: int | None = None,
             episode_length: int = 1000, impl: str = "jax", worlds: int = 1) -> Env:
    """The task ``name`` with the solver settings given (None: the task's own default), its
    physics under ``impl`` (``jax`` or ``warp``, as :func:`ctjax.tasks.physics.resolve` gives)
    sized for ``worlds`` envs stepped together."""
    if name.startswith(GYM_PREFIX):
        from ctjax.tasks import gym  # imports gymnasium's models only when asked for

        return gym.make_env(name[len(GYM_PREFIX):], iterations, ls_iterations, episode_length,
                            impl, worlds)
    from ctjax.tasks import brax_mjx

    return brax_mjx.make_env(name, iterations, ls_iterations, episode_length, impl, worlds)
