"""The evaluation's episodes against a numpy rollout of the toy env."""

import jax
import jax.numpy as jnp
import numpy as np

from ctjax.evaluate import make_evaluate
from tests.conftest import toy_env

EPISODES, LENGTH = 6, 7


def _act(gain, obs):
    """Pushes the point along x in proportion to its offset: the further from the centre an
    episode starts, the sooner it leaves the box. obs: [episodes, 3] -> [episodes, 2]."""
    return jnp.stack([gain * obs[:, 0], jnp.zeros(obs.shape[0])], axis=-1)


def _numpy_rollout(gain: float, start: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(returns, steps): each episode's reward summed up to and including the step that leaves
    the unit box, or over ``LENGTH`` steps if it never does. start: [episodes, 3] float64."""
    returns, steps = np.zeros(len(start)), np.zeros(len(start), int)
    for episode, obs in enumerate(start):
        obs = obs.copy()
        while steps[episode] < LENGTH:
            obs[0] += 0.3 * gain * obs[0]
            returns[episode] -= np.sum(obs ** 2)
            steps[episode] += 1
            if np.any(np.abs(obs) > 1.0):
                break
    return returns, steps


def test_each_episode_counts_its_rewards_until_it_falls_or_its_time_runs_out():
    env = toy_env(episode_length=LENGTH)
    evaluate = make_evaluate(env, _act, EPISODES)
    gains = [1.5, 10.0]
    keys = jax.random.split(jax.random.PRNGKey(0), len(gains))
    returns, overflow = jax.jit(jax.vmap(evaluate))(jnp.array(gains), keys)
    returns = np.asarray(returns)
    assert np.asarray(overflow).tolist() == [0, 0]

    steps = []
    for member, (gain, key) in enumerate(zip(gains, keys)):
        start = np.asarray(jax.vmap(env.reset)(jax.random.split(key, EPISODES)).obs, np.float64)
        expected, taken = _numpy_rollout(gain, start)
        np.testing.assert_allclose(returns[member], expected, rtol=1e-5)
        steps.extend(taken)
    # both ends are covered: episodes that fall early and episodes the time limit cuts
    assert min(steps) < LENGTH and max(steps) == LENGTH and len(set(steps)) > 2, steps


def test_the_evaluation_stops_at_its_episode_length_even_if_the_env_would_run_on():
    runs_on = toy_env(episode_length=10 * LENGTH)._replace(episode_length=LENGTH)
    evaluate = make_evaluate(runs_on, _act, EPISODES)
    gain, key = 0.1, jax.random.PRNGKey(1)  # a weak push: no episode leaves the box
    returns = np.asarray(jax.jit(evaluate)(jnp.array(gain), key)[0])

    start = np.asarray(jax.vmap(runs_on.reset)(jax.random.split(key, EPISODES)).obs, np.float64)
    expected, taken = _numpy_rollout(gain, start)
    assert set(taken) == {LENGTH}
    np.testing.assert_allclose(returns, expected, rtol=1e-5)
