"""The MJX env wrapper: termination vs truncation, the true final obs, fresh resets, NaN guard."""

import dataclasses
from functools import lru_cache, partial

import jax
import jax.numpy as jnp
import numpy as np
import pytest
from brax.mjx import pipeline as brax_pipeline

from ctjax.tasks.brax_mjx import (brax_environment, carried, kinematic_init, make_env,
                                  pipeline_state)

LIMIT = 5
# The tests against Brax's own env share its compiled reset and step, one worker per env.
BRAX_OWN = [pytest.param(name, marks=pytest.mark.xdist_group(f"brax-{name}"))
            for name in ("hopper", "ant")]


def as_brax(pipeline):
    """The Brax pipeline state within the wrapper's (which adds the step's ``overflow``)."""
    return brax_pipeline.State(**{f.name: getattr(pipeline, f.name)
                                  for f in dataclasses.fields(brax_pipeline.State)})


@lru_cache(maxsize=None)
def brax_own(name):
    """Brax's own env ``name``, with its reset and step jitted: ``(env, reset, step)``."""
    env = brax_environment(name)
    return env, jax.jit(env.reset), jax.jit(env.step)


@pytest.fixture(scope="module")
def hopper():
    env = make_env("hopper", episode_length=LIMIT)
    return env, jax.jit(env.reset), jax.jit(env.step)


def _rollout(step, state, steps, key):
    zero = jnp.zeros(3)
    outs = []
    for i in range(steps):
        state, out = step(state, zero, jax.random.fold_in(key, i))
        outs.append(out)
    return state, outs


def test_time_limit_truncates_without_terminating(hopper):
    env, reset, step = hopper
    state, outs = _rollout(step, reset(jax.random.PRNGKey(0)), LIMIT, jax.random.PRNGKey(1))
    assert [bool(o.truncated) for o in outs] == [False] * (LIMIT - 1) + [True]
    assert not any(bool(o.terminated) for o in outs)
    assert int(state.t) == 0 and float(state.episode_return) == 0.0
    np.testing.assert_allclose(float(outs[-1].episode_return), sum(float(o.reward) for o in outs),
                               rtol=1e-5)


def test_falling_terminates_and_is_not_a_truncation(hopper):
    env, reset, step = hopper
    state = reset(jax.random.PRNGKey(2))
    tilted = state.physics.qpos.at[2].set(0.5)  # torso pitch beyond 0.2 rad
    state = state.replace(physics=state.physics.replace(qpos=tilted))
    state, out = step(state, jnp.zeros(3), jax.random.PRNGKey(3))
    assert bool(out.terminated) and not bool(out.truncated) and bool(out.finite)
    assert int(state.t) == 0


def test_last_next_obs_is_the_true_successor_not_the_reset(hopper):
    env, reset, step = hopper
    state, _ = _rollout(step, reset(jax.random.PRNGKey(4)), LIMIT - 1, jax.random.PRNGKey(5))
    # The last step's reset key changes the next episode's start, never the true s_{t+1}.
    ends = [step(state, jnp.zeros(3), jax.random.PRNGKey(k)) for k in (6, 7)]
    (first_state, first), (second_state, second) = ends
    assert bool(first.truncated) and bool(second.truncated)
    np.testing.assert_array_equal(np.asarray(first.next_obs), np.asarray(second.next_obs))
    assert not np.array_equal(np.asarray(first_state.obs), np.asarray(second_state.obs))
    assert not np.allclose(np.asarray(first.next_obs), np.asarray(first_state.obs))
    np.testing.assert_allclose(np.asarray(first.next_obs), np.asarray(state.obs), atol=0.5)


def test_every_episode_end_resets_with_a_fresh_key(hopper):
    env, reset, step = hopper
    state = reset(jax.random.PRNGKey(6))
    starts = [np.asarray(state.obs)]
    for episode in range(3):
        state, _ = _rollout(step, state, LIMIT, jax.random.PRNGKey(10 + episode))
        starts.append(np.asarray(state.obs))
    for i in range(len(starts)):
        for j in range(i):
            assert not np.array_equal(starts[i], starts[j])


def test_non_finite_physics_ends_the_episode_and_is_counted(hopper):
    env, reset, step = hopper
    state = reset(jax.random.PRNGKey(7))
    state, _ = step(state, jnp.zeros(3), jax.random.PRNGKey(8))
    broken = state.physics.qvel.at[0].set(jnp.nan)
    state = state.replace(physics=state.physics.replace(qvel=broken))
    state, out = step(state, jnp.zeros(3), jax.random.PRNGKey(9))
    assert not bool(out.finite) and bool(out.truncated) and not bool(out.terminated)
    assert int(state.nonfinite) == 1 and int(state.t) == 0
    assert np.all(np.isfinite(np.asarray(state.obs))) and float(out.reward) == 0.0
    assert np.all(np.isfinite(np.asarray(out.next_obs)))
    state, out = step(state, jnp.zeros(3), jax.random.PRNGKey(10))
    assert bool(out.finite)


@pytest.mark.parametrize("name, sizes, solver", [("walker", (17, 6), (2, 6)),
                                                 ("ant", (27, 8), (1, 4)),
                                                 ("cheetah", (17, 6), (2, 6))])
def test_every_env_resets_to_its_obs_size_under_its_solver_default_or_the_given_one(
        name, sizes, solver):
    env = make_env(name)
    assert (env.obs_size, env.action_size) == sizes
    state = jax.jit(env.reset)(jax.random.PRNGKey(0))
    assert state.obs.shape == (sizes[0],) and np.all(np.isfinite(np.asarray(state.obs)))
    default = brax_environment(name).sys.opt
    assert (default.iterations, default.ls_iterations) == solver  # the README's settings
    given = brax_environment(name, iterations=7, ls_iterations=9).sys.opt
    assert (given.iterations, given.ls_iterations) == (7, 9)


@pytest.mark.parametrize("name", BRAX_OWN)
def test_kinematic_reset_starts_the_same_episode_as_brax_reset(name):
    brax_reset, reset, step = brax_own(name)
    kinematic = brax_environment(name)
    kinematic.pipeline_init = kinematic_init(kinematic.sys)
    key = jax.random.PRNGKey(5)
    expected, state = reset(key), jax.jit(kinematic.reset)(key)
    as_brax_state = state.replace(pipeline_state=as_brax(state.pipeline_state))
    assert jax.tree.structure(as_brax_state) == jax.tree.structure(expected)
    actions = jax.random.uniform(jax.random.PRNGKey(1), (8, brax_reset.action_size),
                                 minval=-1.0, maxval=1.0)
    for action in actions:
        np.testing.assert_array_equal(np.asarray(state.obs), np.asarray(expected.obs))
        np.testing.assert_array_equal(np.asarray(state.reward), np.asarray(expected.reward))
        expected, state = step(expected, action), step(state, action)
    np.testing.assert_array_equal(np.asarray(state.pipeline_state.qpos),
                                  np.asarray(expected.pipeline_state.qpos))


@pytest.mark.parametrize("name", BRAX_OWN)
def test_a_frame_from_the_carried_physics_is_the_frame_from_the_whole_state(name):
    """Brax's own reset and physics frames (full forward passes, the whole ``mjx.Data``), each
    frame also taken from a state rebuilt from ``carried`` alone: one compiled frame, so the
    same to the bit unless ``mjx.step`` reads something ``Physics`` leaves out (e.g. the
    solver's warm start)."""
    env, reset, _ = brax_own(name)
    frame = jax.jit(lambda state, action: brax_pipeline.step(env.sys, state, action))
    rebuilt = jax.jit(lambda state: pipeline_state(env.sys, carried(state)))
    state = reset(jax.random.PRNGKey(5)).pipeline_state
    assert jax.tree.structure(as_brax(rebuilt(state))) == jax.tree.structure(state)
    actions = jax.random.uniform(jax.random.PRNGKey(2), (12, env.action_size),
                                 minval=-1.0, maxval=1.0)
    for action in actions:
        expected, stepped = frame(state, action), frame(rebuilt(state), action)
        jax.tree.map(np.testing.assert_array_equal, carried(stepped), carried(expected))
        state = expected
    assert np.any(np.asarray(state.qacc_warmstart) != 0.0)


@pytest.mark.parametrize("name", BRAX_OWN)
def test_an_env_step_matches_brax_own_step(name):
    """The wrapper's reset, and each step from the state Brax's own env (the whole pipeline
    state carried through its frames) reached: the same observation, reward, termination and
    next ``Physics``. Each step starts from Brax's state because two programs compiled apart
    round differently in the last bits, and over ten steps the ant's contacts grew that to
    5e-5 (mujoco-mjx 4.2, the tests' XLA flags); one step stays within 4e-6. A field the task
    or the next frame reads but the wrapper leaves at zero would be off by far more."""
    env, (_, brax_reset, brax_step) = make_env(name), brax_own(name)
    step = jax.jit(env.advance)
    key = jax.random.PRNGKey(9)
    state, expected = env.reset(key), brax_reset(key)
    np.testing.assert_array_equal(np.asarray(state.obs), np.asarray(expected.obs))
    actions = jax.random.uniform(jax.random.PRNGKey(4), (10, env.action_size),
                                 minval=-1.0, maxval=1.0)
    close = partial(np.testing.assert_allclose, rtol=1e-4, atol=1e-5)
    for action in actions:
        state = state.replace(physics=carried(expected.pipeline_state), obs=expected.obs)
        (state, out), expected = step(state, action), brax_step(expected, action)
        close(np.asarray(out.next_obs), np.asarray(expected.obs))
        close(float(out.reward), float(expected.reward))
        assert bool(out.terminated) == bool(expected.done > 0.5)
        jax.tree.map(close, state.physics, carried(expected.pipeline_state))
