"""Gymnasium's v4 MuJoCo tasks on MJX: Hopper, Walker2d, Ant (without contact forces, its
default) and HalfCheetah, as ``env=gym/hopper`` and so on.

Gymnasium's v4 tasks are Gym v2's, the paper's, on current MuJoCo bindings. What makes them
the same task here:
- Gymnasium's own XML models, read from the installed ``gymnasium`` package, with their
  integrators (RK4 for hopper, walker and ant; Euler for cheetah) and timesteps; the solver's
  iterations are the model's own unless ``physics.iterations`` / ``physics.ls_iterations``
  say otherwise;
- the same frame skip, reset noise, observation, reward terms and healthy rules
  (:data:`TASKS`), and the time limit as a truncation;
- a reset runs ``mjx.forward`` as Gymnasium's ``set_state`` runs ``mj_forward``, so that the
  first step's solver warm start and the torso position the ant's reward reads are Gymnasium's;
- the physics steps under MJX's JAX or Warp implementation (``physics.impl``).

The ant's forward reward reads the torso's ``xpos``, which MuJoCo computes at the start of each
physics step (before integrating): the value kept in ``GymPhysics.torso_xy`` is the one left
by the step's last frame, as Gymnasium reads it.
"""

from __future__ import annotations

import contextlib
import os
import re
import sys
import tempfile
from dataclasses import dataclass
from pathlib import Path
from typing import Callable

import chex
import jax
import jax.numpy as jnp
import mujoco
from flax import struct

from ctjax.tasks import physics as implementations
from ctjax.tasks.interface import (Env, EnvState, StepOutput, all_finite, autoreset,
                                   finish_step, initial_state)
from ctjax.tasks.physics import mjx


@dataclass(frozen=True)
class Task:
    """One Gymnasium v4 task's constants: the defaults of its ``__init__``."""

    xml: str
    frame_skip: int
    reset_noise: float
    qvel_noise: str  # "uniform": U(-noise, noise); "normal": noise * N(0, 1)
    obs_start: int  # qpos[obs_start:] is observed (the x, or x and y, are not)
    clip_qvel: bool  # the observed qvel clipped to [-10, 10]
    ctrl_cost: float
    healthy: Callable[[jax.Array, jax.Array], jax.Array] | None  # (qpos, qvel) -> bool
    forward_body: str | None  # None: qpos[0] is the forward position; else a body's xpos


def _inside(value, low, high):
    return (low < value) & (value < high)


def hopper_healthy(qpos, qvel):
    state = jnp.concatenate([qpos, qvel])[2:]
    return (jnp.all(_inside(state, -100.0, 100.0)) & (qpos[1] > 0.7)
            & _inside(qpos[2], -0.2, 0.2))


def walker_healthy(qpos, qvel):
    return _inside(qpos[1], 0.8, 2.0) & _inside(qpos[2], -1.0, 1.0)


def ant_healthy(qpos, qvel):
    finite = jnp.all(jnp.isfinite(qpos)) & jnp.all(jnp.isfinite(qvel))
    return finite & (0.2 <= qpos[2]) & (qpos[2] <= 1.0)


TASKS = {
    "hopper": Task("hopper.xml", 4, 5e-3, "uniform", 1, True, 1e-3, hopper_healthy, None),
    "walker": Task("walker2d.xml", 4, 5e-3, "uniform", 1, True, 1e-3, walker_healthy, None),
    "ant": Task("ant.xml", 5, 0.1, "normal", 2, False, 0.5, ant_healthy, "torso"),
    "cheetah": Task("half_cheetah.xml", 5, 0.1, "normal", 1, False, 0.1, None, None),
}
HEALTHY_REWARD = 1.0  # hopper, walker, ant; paid while healthy (and so on every step taken)


def model_path(name: str) -> Path:
    """Gymnasium's XML for task ``name``, from the installed package."""
    try:
        import gymnasium
    except ImportError:
        raise ImportError(f"env=gym/{name} needs gymnasium: pip install -e '.[gym]'") from None
    return Path(gymnasium.__file__).parent / "envs" / "mujoco" / "assets" / TASKS[name].xml


SETTOTALMASS_NOTICE = re.compile(
    r"WARNING: compiler attribute 'settotalmass' is deprecated[^\n]*\n\n?")


@contextlib.contextmanager
def _without_settotalmass_notice():
    """MuJoCo's compiler warns on stderr about half_cheetah.xml's deprecated ``settotalmass``;
    the model is Gymnasium's as it ships, so the notice says nothing a user can act on. The
    compiler's other output passes."""
    sys.stderr.flush()
    saved = os.dup(2)
    with tempfile.TemporaryFile(mode="w+") as printed:
        os.dup2(printed.fileno(), 2)
        try:
            yield
        finally:
            os.dup2(saved, 2)
            os.close(saved)
            printed.seek(0)
            sys.stderr.write(SETTOTALMASS_NOTICE.sub("", printed.read()))


def load_model(name: str) -> mujoco.MjModel:
    with _without_settotalmass_notice():
        return mujoco.MjModel.from_xml_path(str(model_path(name)))


def solver_defaults(name: str) -> tuple[int, int]:
    """The model's own ``(iterations, ls_iterations)``."""
    model = load_model(name)
    return int(model.opt.iterations), int(model.opt.ls_iterations)


@struct.dataclass
class GymPhysics:
    """What of an MJX state outlives a step, and the torso position the ant's reward reads."""
    qpos: jax.Array
    qvel: jax.Array
    act: jax.Array
    qacc_warmstart: jax.Array
    time: jax.Array
    forward_xy: jax.Array  # [2] the forward body's xpos as the last frame left it (ant only)


def observe(task: Task, qpos: jax.Array, qvel: jax.Array) -> jax.Array:
    velocity = jnp.clip(qvel, -10.0, 10.0) if task.clip_qvel else qvel
    return jnp.concatenate([qpos[task.obs_start:], velocity]).astype(jnp.float32)


def reward_and_termination(task: Task, before_x, after_x, dt: float, action, qpos, qvel):
    """Gymnasium's reward ``x velocity + healthy reward - ctrl cost`` and its ``terminated``."""
    reward = (after_x - before_x) / dt - task.ctrl_cost * jnp.sum(jnp.square(action))
    if task.healthy is None:
        return reward, jnp.array(False)
    return reward + HEALTHY_REWARD, ~task.healthy(qpos, qvel)


def make_env(name: str, iterations: int | None = None, ls_iterations: int | None = None,
             episode_length: int = 1000, impl: str = "jax", worlds: int = 1,
             model: mujoco.MjModel | None = None) -> Env:
    """Gymnasium's v4 task ``name`` (hopper, walker, ant, cheetah) on MJX's ``impl``
    (``jax`` or ``warp``), sized for ``worlds`` envs stepped together; ``model`` replaces
    Gymnasium's XML model of the task (an edited copy of :func:`load_model`'s, say)."""
    task, model = TASKS[name], model or load_model(name)
    if iterations is not None:
        model.opt.iterations = iterations
    if ls_iterations is not None:
        model.opt.ls_iterations = ls_iterations
    sys, blank = implementations.put(model, impl, f"gym/{name}", worlds)
    dt = float(model.opt.timestep) * task.frame_skip
    init_qpos, init_qvel = jnp.asarray(model.qpos0), jnp.zeros(model.nv)
    body = (mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, task.forward_body)
            if task.forward_body else None)

    def forward_position(physics: GymPhysics) -> jax.Array:
        return physics.qpos[0] if body is None else physics.forward_xy[0]

    def carried(data) -> GymPhysics:
        xy = data.xpos[body, :2] if body is not None else jnp.zeros(2)
        return GymPhysics(qpos=data.qpos, qvel=data.qvel, act=data.act,
                          qacc_warmstart=data.qacc_warmstart, time=data.time, forward_xy=xy)

    def data_of(physics: GymPhysics, ctrl=None):
        data = blank.replace(
            qpos=physics.qpos, qvel=physics.qvel, act=physics.act,
            qacc_warmstart=physics.qacc_warmstart, time=physics.time)
        return data if ctrl is None else data.replace(ctrl=ctrl)

    def reset(key: jax.Array) -> EnvState:
        position_key, velocity_key = jax.random.split(key)
        noise = task.reset_noise
        qpos = init_qpos + jax.random.uniform(position_key, (model.nq,), minval=-noise,
                                              maxval=noise)
        if task.qvel_noise == "uniform":
            qvel = init_qvel + jax.random.uniform(velocity_key, (model.nv,), minval=-noise,
                                                  maxval=noise)
        else:
            qvel = init_qvel + noise * jax.random.normal(velocity_key, (model.nv,))
        data = mjx.forward(sys, blank.replace(qpos=qpos, qvel=qvel))
        # mjx.forward normalises the ant's quaternion in qpos; mj_forward leaves it as drawn,
        # and Gymnasium observes it so (the first physics step normalises it in both).
        physics = carried(data).replace(qpos=qpos)
        return initial_state(physics, observe(task, qpos, qvel))

    def advance(state: EnvState, action: jax.Array) -> tuple[EnvState, StepOutput]:
        """One env step (``frame_skip`` physics steps) with no reset."""
        chex.assert_shape(action, (model.nu,))

        def frame(data, _):
            return mjx.step(sys, data), None

        data, _ = jax.lax.scan(frame, data_of(state.physics, action), (), task.frame_skip)
        physics = carried(data)
        reward, terminated = reward_and_termination(
            task, forward_position(state.physics), forward_position(physics), dt, action,
            physics.qpos, physics.qvel)
        obs = observe(task, physics.qpos, physics.qvel)
        finite = all_finite(obs, reward, physics.qpos, physics.qvel)
        return finish_step(state, physics, obs, reward, terminated, finite,
                           implementations.overflowed(data), episode_length)

    reset, advance = jax.jit(reset), jax.jit(advance)
    obs_size = model.nq - task.obs_start + model.nv
    return Env(name=f"gym/{name}", obs_size=obs_size, action_size=model.nu,
               episode_length=episode_length, reset=reset, advance=advance,
               step=autoreset(reset, advance))
