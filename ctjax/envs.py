"""Brax MJX locomotion tasks as pure ``reset``/``step`` functions with a time limit.

What the wrapper adds to Brax's environments:
- termination (the body fell) and truncation (the time limit ran out) are kept apart;
- the true last observation of an episode is returned as ``next_obs``; the reset observation
  that follows it is nobody's successor;
- every episode end is followed by a fresh reset drawn with the key passed to ``step``;
- a non-finite physics state ends the episode, is counted, and is flagged ``finite=False`` so
  that the caller keeps it out of the replay buffer;
- the MJX solver's ``iterations`` and ``ls_iterations`` are set per env;
- the state carried from step to step, and from one physics frame to the next within a step,
  is MJX's persistent state only (``Physics``), not the whole ``mjx.Data``: every other field
  is recomputed by the next ``mjx.step``;
- a reset computes body positions only (``kinematic_init``), not a full forward pass.
"""

from __future__ import annotations

import contextlib
import io
import re
import sys
import warnings
from typing import Any, Callable, NamedTuple

import chex
import jax
import jax.numpy as jnp
from flax import struct

from ctjax.solver import SOLVER_DEFAULTS

# MJX prints these on stdout when the optional warp backend is absent, and Brax warns that it
# is no longer maintained (ctjax uses its MJX models and pipeline, which MJX maintains); both
# come on every run. Exactly these are silenced; other output and warnings pass.
WARP_NOTICE = re.compile(r"^Failed to import (mujoco_)?warp: .*\n?", re.MULTILINE)
warnings.filterwarnings("ignore", message="Brax System, piplines and environments are not "
                        "actively being maintained", category=UserWarning)


@contextlib.contextmanager
def _without_warp_notice():
    printed = io.StringIO()
    with contextlib.redirect_stdout(printed):
        yield
    sys.stdout.write(WARP_NOTICE.sub("", printed.getvalue()))


with _without_warp_notice():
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


def pipeline_state(sys, physics: Physics):
    """A Brax MJX pipeline state holding ``physics``; its derived fields are ``mjx.make_data``'s
    zeros (``xd`` too), which the next ``mjx.step`` overwrites before anything reads them."""
    data = mjx.make_data(sys).replace(qpos=physics.qpos, qvel=physics.qvel, act=physics.act,
                                      qacc_warmstart=physics.qacc_warmstart, time=physics.time)
    fields = dict(data.__dict__)
    # Brax's State holds Brax's Contact type; make_data's empty contacts, reformatted.
    contact = data._impl.contact if hasattr(data, "_impl") else data.contact
    fields["contact"] = brax_pipeline._reformat_contact(sys, contact)
    still = jnp.zeros_like(physics.x.pos)
    return brax_pipeline.State(q=data.qpos, qd=data.qvel, x=physics.x,
                               xd=Motion(vel=still, ang=still), **fields)


@struct.dataclass
class EnvState:
    physics: Any  # the env's persistent state: ``Physics`` for the MJX tasks
    obs: jax.Array  # [obs_size] float32
    t: jax.Array  # int32 steps taken in this episode
    episode_return: jax.Array  # float32 return so far in this episode
    nonfinite: jax.Array  # int32 episodes ended by a non-finite physics state, ever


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


def finish_step(state: EnvState, physics: Any, obs: jax.Array, reward: jax.Array,
                terminated: jax.Array, finite: jax.Array,
                episode_length: int) -> tuple[EnvState, StepOutput]:
    """One step's next state and output from the task's raw ``obs``, ``reward`` and
    ``terminated``: a non-finite step (``finite`` False) gives zeros, is counted and ends the
    episode as a truncation, as the time limit does."""
    reward = jnp.where(finite, reward, 0.0)
    next_obs = jnp.where(finite, obs, 0.0)
    terminated = finite & terminated
    truncated = ~terminated & ((state.t + 1 >= episode_length) | ~finite)
    episode_return = state.episode_return + reward
    ended = terminated | truncated
    next_state = EnvState(physics=physics, obs=next_obs, t=state.t + 1,
                          episode_return=episode_return,
                          nonfinite=state.nonfinite + (~finite).astype(jnp.int32))
    output = StepOutput(next_obs=next_obs, reward=reward, terminated=terminated,
                        truncated=truncated, finite=finite,
                        episode_return=jnp.where(ended, episode_return, 0.0))
    return next_state, output


def autoreset(reset: Callable[[jax.Array], EnvState],
              advance: Callable[[EnvState, jax.Array], tuple[EnvState, StepOutput]]):
    """``step(state, action, key)``: ``advance``, then a fresh reset seeded by ``key`` wherever
    the episode ended. The non-finite counter carries over the reset."""
    def step(state: EnvState, action: jax.Array, key: jax.Array) -> tuple[EnvState, StepOutput]:
        stepped, output = advance(state, action)
        fresh = reset(key).replace(nonfinite=stepped.nonfinite)
        next_state = jax.tree.map(lambda new, old: jnp.where(output.ended, new, old),
                                  fresh, stepped)
        return next_state, output
    return step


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
        data = mjx.kinematics(sys, data.replace(qpos=q, qvel=qd))
        x = Transform(pos=data.xpos[1:], rot=data.xquat[1:])
        physics = Physics(qpos=data.qpos, qvel=data.qvel,
                          act=data.act if act is None else act,
                          qacc_warmstart=data.qacc_warmstart, time=data.time, x=x)
        state = pipeline_state(sys, physics)
        return state if ctrl is None else state.replace(ctrl=ctrl)
    return init


def physics_frames(brax_env) -> Callable:
    """A ``pipeline_step`` for Brax's MJX envs whose loop over the task's physics frames
    carries ``Physics`` instead of the whole pipeline state; each frame is Brax's own
    ``mjx.step`` of the state rebuilt from it. The result holds the last frame's ``Physics``
    (the tasks' reward and observation read its positions, velocities and body frames) and
    zeros in every derived field. A smaller loop carry compiles faster, and JAX batches the
    loop's body once instead of twice (the zeros would enter it unbatched and leave batched)."""
    sys = brax_env.sys
    frames = int(round(float(brax_env.dt / sys.opt.timestep)))

    def step(state, action: jax.Array):
        def frame(physics: Physics, _):
            return carried(brax_pipeline.step(sys, pipeline_state(sys, physics), action)), None
        physics, _ = jax.lax.scan(frame, carried(state), (), frames)
        return pipeline_state(sys, physics)
    return step


def make_env(name: str, iterations: int | None = None, ls_iterations: int | None = None,
             episode_length: int = 1000) -> Env:
    """Builds the task ``name`` (hopper, walker, ant, cheetah) on the MJX backend."""
    brax_env = brax_environment(name, iterations, ls_iterations)
    brax_env.pipeline_init = kinematic_init(brax_env.sys)
    brax_env.pipeline_step = physics_frames(brax_env)

    def reset(key: jax.Array) -> EnvState:
        started = brax_env.reset(key)
        zero = jnp.zeros((), jnp.int32)
        return EnvState(physics=carried(started.pipeline_state), obs=started.obs, t=zero,
                        episode_return=jnp.zeros(()), nonfinite=zero)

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
                           stepped.done > 0.5, finite, episode_length)

    # Brax's observation_size runs reset eagerly, op by op (half a minute on CPU); a shape
    # trace gives the same number for free.
    obs_size = jax.eval_shape(brax_env.reset, jax.random.PRNGKey(0)).obs.shape[-1]
    # Jitted, MJX is traced once per process and shape rather than once per program: the
    # warm-up, learning and evaluation programs share the traces (a third of their lowering).
    reset, advance = jax.jit(reset), jax.jit(advance)
    return Env(name=name, obs_size=obs_size,
               action_size=brax_env.action_size, episode_length=episode_length,
               reset=reset, advance=advance, step=autoreset(reset, advance))
