"""The two task families behind ``env=``: Brax's MJX ports (``hopper``, ``walker``, ``ant``,
``cheetah``; :mod:`ctjax.envs`) and Gymnasium's v4 tasks on MJX (``gym/hopper`` and so on;
:mod:`ctjax.gym_tasks`, which needs the ``gym`` extra). Both give the same :class:`Env`."""

from __future__ import annotations

from ctjax import envs
from ctjax.envs import Env

GYM_PREFIX = "gym/"


def make_env(name: str, iterations: int | None = None, ls_iterations: int | None = None,
             episode_length: int = 1000) -> Env:
    """The task ``name`` with the solver settings given (None: the task's own default)."""
    if name.startswith(GYM_PREFIX):
        from ctjax import gym_tasks  # imports gymnasium's models only when asked for

        return gym_tasks.make_env(name[len(GYM_PREFIX):], iterations, ls_iterations,
                                  episode_length)
    return envs.make_env(name, iterations, ls_iterations, episode_length)
