"""Brax's MJX locomotion tasks (hopper, walker, ant, cheetah) as an :class:`Env`.

What the wrapper adds to Brax's environments, beside the shared rules of
:mod:`ctjax.tasks.interface`:
- the MJX solver's ``iterations`` and ``ls_iterations`` are set per env;
- the physics steps under MJX's JAX or Warp implementation (``physics.impl``); Brax's task
  code (reward, observation, termination) is the same under both;
- the state carried from step to step, and from one physics frame to the next within a step,
  is MJX's persistent state only (``Physics``), not the whole ``mjx.Data``: every other field
  is recomputed by the next ``mjx.step``;
- a reset computes body positions only (``kinematic_init``), not a full forward pass.
"""

from __future__ import annotations

import copy
import warnings
from typing import Callable

import chex
import jax
import jax.numpy as jnp
from flax import struct

from ctjax.tasks import physics as implementations
from ctjax.tasks.interface import (Env, EnvState, StepOutput, all_finite, autoreset,
                                   finish_step, initial_state)
from ctjax.tasks.solver import SOLVER_DEFAULTS

# Brax warns that it is no longer maintained (ctjax uses its MJX models and task code, which
# MJX maintains) on every run; exactly this warning is silenced.
warnings.filterwarnings("ignore", message="Brax System, piplines and environments are not "
                        "actively being maintained", category=UserWarning)

with implementations.without_warp_notice():
    from brax.base import Motion, Transform
    from brax.envs.base import State as BraxState
    from brax.mjx import pipeline as brax_pipeline
    from mujoco import mjx

BRAX_NAMES = {"hopper": "hopper", "walker": "walker2d", "ant": "ant", "cheetah": "halfcheetah"}


@struct.dataclass
class Physics:
    """What of an MJX state outlives a step. ``mjx.step`` derives every other field of
    ``mjx.Data`` (frames, inertias, contacts, constraints, forces) from these and the control;
    the body frames of the last forward pass are kept because Brax's tasks read the previous
    step's torso position for the forward reward."""
    qpos: jax.Array  # [nq]
    qvel: jax.Array  # [nv]
    act: jax.Array  # [na] actuator activations (empty for these tasks)
    qacc_warmstart: jax.Array  # [nv] the constraint solver's starting point
    time: jax.Array  # float32 simulated seconds
    x: Transform  # frames of bodies 1..nbody-1: pos [nbody-1, 3], rot [nbody-1, 4]


def carried(pipeline_state) -> Physics:
    """The persistent part of a Brax MJX pipeline state."""
    return Physics(qpos=pipeline_state.qpos, qvel=pipeline_state.qvel, act=pipeline_state.act,
                   qacc_warmstart=pipeline_state.qacc_warmstart, time=pipeline_state.time,
                   x=pipeline_state.x)


def after_step(data) -> Physics:
    """The persistent part of MJX data that ``mjx.step`` (or the kinematics) returned."""
    return Physics(qpos=data.qpos, qvel=data.qvel, act=data.act,
                   qacc_warmstart=data.qacc_warmstart, time=data.time,
                   x=Transform(pos=data.xpos[1:], rot=data.xquat[1:]))


class PipelineState(brax_pipeline.State):  # a dataclass and pytree, as MJX's classes make it
    """Brax's MJX pipeline state, and whether the step that made it overflowed MuJoCo Warp's
    capacity (the tasks' code passes the pipeline state through untouched)."""
    overflow: jax.Array


def pipeline_state(sys, physics: Physics, overflow=False) -> PipelineState:
    """A Brax MJX pipeline state holding ``physics``; its derived fields are ``mjx.make_data``'s
    zeros (``xd`` too), which the next ``mjx.step`` overwrites before anything reads them."""
    data = mjx.make_data(sys).replace(qpos=physics.qpos, qvel=physics.qvel, act=physics.act,
                                      qacc_warmstart=physics.qacc_warmstart, time=physics.time)
    fields = dict(data.__dict__)
    # Brax's State holds Brax's Contact type; make_data's empty contacts, reformatted.
    contact = data._impl.contact if hasattr(data, "_impl") else data.contact
    fields["contact"] = brax_pipeline._reformat_contact(sys, contact)
    still = jnp.zeros_like(physics.x.pos)
    return PipelineState(q=data.qpos, qd=data.qvel, x=physics.x,
                         xd=Motion(vel=still, ang=still), overflow=jnp.asarray(overflow),
                         **fields)


def brax_environment(name: str, iterations: int | None = None,
                     ls_iterations: int | None = None):
    """Brax's own env for ``name`` on the MJX backend, with the solver settings applied (the
    benchmark hands it to Brax's trainer too)."""
    from brax import envs as brax_envs

    default_iterations, default_ls = SOLVER_DEFAULTS[name]
    brax_env = brax_envs.get_environment(BRAX_NAMES[name], backend="mjx")
    brax_env.sys = brax_env.sys.tree_replace({
        "opt.iterations": iterations or default_iterations,
        "opt.ls_iterations": ls_iterations or default_ls,
    })
    return brax_env


def kinematic_init(sys) -> Callable:
    """A ``pipeline_init`` for Brax's MJX envs that runs MJX's kinematics in place of
    ``mjx.forward``.

    A reset's observation and the next step's reward read only joint positions, velocities and
    body positions, and ``mjx.step`` recomputes everything else from the persistent state (the
    solver's warm start being ``mjx.forward``'s zeros at a reset too), so the episode that
    follows is the same to the bit. What is left out (inertias, collision, constraints, the
    solver's loops) is the costliest part to compile and to run, and every step of a vmapped
    program runs its reset.
    """
    def init(q: jax.Array, qd: jax.Array, act: jax.Array | None = None,
             ctrl: jax.Array | None = None):
        data = mjx.make_data(sys)
        physics = after_step(mjx.kinematics(sys, data.replace(qpos=q, qvel=qd)))
        state = pipeline_state(sys, physics if act is None else physics.replace(act=act))
        return state if ctrl is None else state.replace(ctrl=ctrl)
    return init


def warp_model(sys):
    """The MjModel behind Brax's System ``sys`` with the solver options Brax's task code set
    on ``sys`` (timestep, solver, flags, iterations), for MuJoCo Warp."""
    model = copy.deepcopy(sys.mj_model)
    for name in ("timestep", "solver", "disableflags", "iterations", "ls_iterations"):
        setattr(model.opt, name, type(getattr(model.opt, name))(getattr(sys.opt, name)))
    return model


def physics_frames(brax_env, name: str, impl: str, worlds: int) -> Callable:
    """A ``pipeline_step`` for Brax's MJX envs whose loop over the task's physics frames
    carries ``Physics`` instead of the whole pipeline state; each frame is ``mjx.step`` of
    MJX data rebuilt from it under ``impl``, with the action as the control, as Brax's own
    pipeline step does. The result holds the last frame's ``Physics`` (the tasks' reward and
    observation read its positions, velocities and body frames), zeros in every derived field,
    and whether any frame overflowed. A smaller loop carry compiles faster, and JAX batches
    the loop's body once instead of twice (the zeros would enter it unbatched and leave
    batched)."""
    sys = brax_env.sys
    frames = int(round(float(brax_env.dt / sys.opt.timestep)))
    if impl == "warp":
        model, blank = implementations.put(warp_model(sys), impl, name, worlds)
    else:
        model, blank = sys, mjx.make_data(sys)

    def step(state, action: jax.Array):
        def frame(carry, _):
            physics, overflow = carry
            data = mjx.step(model, blank.replace(
                qpos=physics.qpos, qvel=physics.qvel, act=physics.act,
                qacc_warmstart=physics.qacc_warmstart, time=physics.time, ctrl=action))
            return (after_step(data), overflow | implementations.overflowed(data)), None
        start = (carried(state), jnp.zeros((), bool))
        (physics, overflow), _ = jax.lax.scan(frame, start, (), frames)
        return pipeline_state(sys, physics, overflow)
    return step


def make_env(name: str, iterations: int | None = None, ls_iterations: int | None = None,
             episode_length: int = 1000, impl: str = "jax", worlds: int = 1) -> Env:
    """Builds the task ``name`` (hopper, walker, ant, cheetah) on MJX's ``impl``
    (``jax`` or ``warp``), sized for ``worlds`` envs stepped together."""
    brax_env = brax_environment(name, iterations, ls_iterations)
    brax_env.pipeline_init = kinematic_init(brax_env.sys)
    brax_env.pipeline_step = physics_frames(brax_env, name, impl, worlds)

    def reset(key: jax.Array) -> EnvState:
        started = brax_env.reset(key)
        return initial_state(carried(started.pipeline_state), started.obs)

    def advance(state: EnvState, action: jax.Array) -> tuple[EnvState, StepOutput]:
        """One env step with no reset: an ended episode's state is left where it ended."""
        chex.assert_shape(action, (brax_env.action_size,))
        # The tasks' step reads only the pipeline state and writes obs, reward, done, metrics.
        previous = BraxState(pipeline_state=pipeline_state(brax_env.sys, state.physics),
                             obs=state.obs, reward=jnp.zeros(()), done=jnp.zeros(()))
        stepped = brax_env.step(previous, action)
        pipeline = stepped.pipeline_state
        finite = all_finite(stepped.obs, stepped.reward, pipeline.q, pipeline.qd)
        return finish_step(state, carried(pipeline), stepped.obs, stepped.reward,
                           stepped.done > 0.5, finite, pipeline.overflow, episode_length)

    # Brax's observation_size runs reset eagerly, op by op (half a minute on CPU); a shape
    # trace gives the same number for free.
    obs_size = jax.eval_shape(brax_env.reset, jax.random.PRNGKey(0)).obs.shape[-1]
    # Jitted, MJX is traced once per process and shape rather than once per program: the
    # warm-up, learning and evaluation programs share the traces (a third of their lowering).
    reset, advance = jax.jit(reset), jax.jit(advance)
    return Env(name=name, obs_size=obs_size,
               action_size=brax_env.action_size, episode_length=episode_length,
               reset=reset, advance=advance, step=autoreset(reset, advance))
