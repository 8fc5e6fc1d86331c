"""Continuous transitions (Eqs. 1-5) against an independent numpy version of the paper's equations."""

import jax
import jax.numpy as jnp
import numpy as np
import optax
import pytest
from scipy import stats

from ctjax import transitions as ct
from ctjax.buffer import Transition
from ctjax.networks import MLP
from tests import reference

B, OBS, ACT = 64, 3, 2


def _params(**overrides) -> ct.MixingParams:
    base = dict(enabled=True, tolerance=0.1, beta=1.0, tune_beta=True, random_pairs=False,
                uniform_ratio=False)
    base.update(overrides)
    return ct.MixingParams(**{k: jnp.asarray(v) for k, v in base.items()})


def _batch(key) -> Transition:
    keys = jax.random.split(key, 5)
    return Transition(obs=jax.random.normal(keys[0], (B, OBS)),
                      action=jax.random.uniform(keys[1], (B, ACT), minval=-1, maxval=1),
                      reward=jax.random.normal(keys[2], (B,)),
                      next_obs=jax.random.normal(keys[3], (B, OBS)),
                      terminated=(jax.random.uniform(keys[4], (B,)) < 0.3).astype(jnp.float32))


def test_ratio_is_zero_where_the_episode_ended():
    ended = jnp.arange(B) % 3 == 0
    eps = ct.sample_ratio(jax.random.PRNGKey(0), jnp.float32(0.7), ended, _params())
    assert np.all(np.asarray(eps)[np.asarray(ended)] == 0.0)
    assert np.all(np.asarray(eps)[~np.asarray(ended)] > 0.0)


def test_ratio_is_zero_when_continuous_transitions_are_off():
    eps = ct.sample_ratio(jax.random.PRNGKey(0), jnp.float32(1.0), jnp.zeros(B, bool),
                          _params(enabled=False))
    assert np.all(np.asarray(eps) == 0.0)


def test_ratio_follows_the_symmetric_beta():
    eps = ct.sample_ratio(jax.random.PRNGKey(1), jnp.float32(0.3), jnp.zeros(20_000, bool),
                          _params())
    eps = np.asarray(eps)
    # Beta(b, b): mean 1/2, variance 1 / (4 (2b + 1)).
    assert abs(eps.mean() - 0.5) < 0.01
    assert abs(eps.var() - 1 / (4 * 1.6)) < 0.005


@pytest.mark.parametrize("beta", [1e-3, 0.05, 0.3, 0.7, 1.0])
def test_symmetric_beta_matches_the_beta_cdf(beta):
    n = 20_000
    draws = np.sort(np.asarray(ct.symmetric_beta(jax.random.PRNGKey(7), jnp.float32(beta), (n,)),
                               np.float64))
    # The largest CDF gap on a grid inside (0, 1), where float32 rounding at the ends (1 - 1e-300
    # is 1.0) does not count; the bound is the Kolmogorov-Smirnov test's at the 0.1% level.
    grid = np.linspace(1e-3, 1 - 1e-3, 999)
    empirical = np.searchsorted(draws, grid, side="right") / n
    assert np.abs(empirical - stats.beta(beta, beta).cdf(grid)).max() < 1.95 / np.sqrt(n)


def test_tiny_beta_gives_finite_ratios_near_the_ends():
    eps = ct.sample_ratio(jax.random.PRNGKey(2), jnp.float32(1e-3), jnp.zeros(5000, bool),
                          _params())
    eps = np.asarray(eps)
    assert np.all(np.isfinite(eps)) and np.mean((eps < 0.01) | (eps > 0.99)) > 0.99


def test_mixing_matches_numpy_on_every_field():
    first, second = _batch(jax.random.PRNGKey(3)), _batch(jax.random.PRNGKey(4))
    eps = jax.random.uniform(jax.random.PRNGKey(5), (B,))
    mixed = ct.mix(first, second, eps)
    e = np.asarray(eps, np.float64)
    for name in ("obs", "action", "reward", "next_obs", "terminated"):
        a = np.asarray(getattr(first, name), np.float64)
        b = np.asarray(getattr(second, name), np.float64)
        expected = a + (e if a.ndim == 1 else e[:, None]) * (b - a)
        np.testing.assert_allclose(np.asarray(getattr(mixed, name)), expected, atol=1e-6)


def _disc():
    network = MLP(hidden=(16, 16), out=OBS + 1)
    params = network.init(jax.random.PRNGKey(6), jnp.zeros((1, OBS + ACT)))
    return network, params


def test_distance_matches_equation_3():
    network, params = _disc()
    first, second = _batch(jax.random.PRNGKey(7)), _batch(jax.random.PRNGKey(8))
    eps = jax.random.uniform(jax.random.PRNGKey(9), (B,))
    mixed = ct.mix(first, second, eps)
    got = ct.distance(network.apply, params, first, second, mixed, eps)

    f = lambda t: reference.mlp(params["params"], np.concatenate([t.obs, t.action], -1))
    e = np.asarray(eps, np.float64)[:, None]
    expected = np.mean((f(mixed) - (f(first) + e * (f(second) - f(first)))) ** 2, axis=-1)
    np.testing.assert_allclose(np.asarray(got), expected, rtol=1e-4, atol=1e-7)


@pytest.mark.parametrize("endpoint", [0.0, 1.0])
def test_distance_is_exactly_zero_at_the_endpoints(endpoint):
    network, params = _disc()
    first, second = _batch(jax.random.PRNGKey(10)), _batch(jax.random.PRNGKey(11))
    eps = jnp.full((B,), endpoint)
    got = ct.distance(network.apply, params, first, second, ct.mix(first, second, eps), eps)
    assert np.all(np.asarray(got) == 0.0)


def test_discriminator_loss_is_mse_on_both_real_transitions():
    network, params = _disc()
    first, second = _batch(jax.random.PRNGKey(12)), _batch(jax.random.PRNGKey(13))
    got = ct.discriminator_loss(network.apply, params, first, second)

    def mse(t):
        pred = reference.mlp(params["params"], np.concatenate([t.obs, t.action], -1))
        target = np.concatenate([t.next_obs, np.asarray(t.reward)[:, None]], -1)
        return np.mean((pred - target) ** 2)
    np.testing.assert_allclose(float(got), mse(first) + mse(second), rtol=1e-5)


def _adam_first_step(beta, distance, tolerance, lr=3e-4, beta_min=1e-3):
    """Closed form of Eq. 5 under Adam's first step: beta - lr * sign(d loss / d beta), clipped."""
    grad = (distance - tolerance) / beta
    return float(np.clip(beta - lr * grad / (abs(grad) + 1e-8), beta_min, 1.0))


@pytest.mark.parametrize("beta, distance, moves", [
    (0.5, 0.4, "down"),  # mixed transitions look off-manifold: less mixing
    (0.5, 0.02, "up"),  # they look authentic: more mixing
    (1.0, 0.02, "stays"),  # already at the upper clip
    (1e-3, 0.4, "stays"),  # already at beta_min
])
def test_temperature_step_moves_beta_toward_the_tolerance(beta, distance, moves):
    optimizer = optax.adam(3e-4)
    beta = jnp.float32(beta)
    new, _ = ct.tune_temperature(beta, optimizer.init(beta), jnp.float32(distance),
                                 jnp.float32(0.1), optimizer, 1e-3)
    expected = _adam_first_step(float(beta), distance, 0.1)
    np.testing.assert_allclose(float(new), expected, rtol=1e-5)
    change = float(new) - float(beta)
    assert {"down": change < 0, "up": change > 0, "stays": change == 0}[moves]
    assert 1e-3 <= float(new) <= 1.0


def test_mixer_update_tunes_only_members_that_tune():
    mixer = ct.make_mixer(OBS, ACT, (16,), disc_lr=3e-4, beta_lr=3e-2, beta_min=1e-3)
    first, second = _batch(jax.random.PRNGKey(14)), _batch(jax.random.PRNGKey(15))
    ended = jnp.zeros(B, bool)
    for params, should_move in [(_params(beta=0.5), True), (_params(beta=0.5, tune_beta=False), False),
                                (_params(beta=0.5, uniform_ratio=True), False),
                                (_params(beta=0.5, enabled=False), False)]:
        state = mixer.init(jax.random.PRNGKey(16), params)
        new_state, mixed, metrics = mixer.update(state, first, second, ended, params,
                                                 jax.random.PRNGKey(17))
        assert (float(new_state.beta) != 0.5) == should_move
        assert np.isfinite(float(metrics["distance"]))
        if not bool(params.enabled):
            np.testing.assert_array_equal(np.asarray(mixed.obs), np.asarray(first.obs))
