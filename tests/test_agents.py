"""SAC and TD3 losses and targets against a numpy reference; TD3's actor delay in the loop."""

import jax
import jax.numpy as jnp
import numpy as np

from ctjax import config
from ctjax.buffer import Transition
from ctjax.members import expand, member_params
from ctjax.sac import make_sac
from ctjax.td3 import make_td3
from ctjax.trainer import compile_members
from tests import reference
from tests.conftest import toy_trainer

OBS, ACT, GAMMA, TAU = 3, 2, 0.99, 0.005


def _batch() -> Transition:
    """Three hand-written transitions; the last one terminates."""
    return Transition(
        obs=jnp.array([[0.1, -0.2, 0.3], [0.5, 0.0, -0.4], [-0.3, 0.8, 0.2]]),
        action=jnp.array([[0.2, -0.7], [0.9, 0.1], [-0.5, 0.5]]),
        reward=jnp.array([1.0, -0.5, 2.0]),
        next_obs=jnp.array([[0.2, -0.1, 0.25], [0.45, 0.1, -0.3], [-0.2, 0.7, 0.1]]),
        terminated=jnp.array([0.0, 0.0, 1.0]))


def _np(tree):
    return jax.tree.map(lambda x: np.asarray(x, np.float64), tree)


def test_sac_critic_target_and_loss_match_numpy():
    agent = make_sac(OBS, ACT, hidden=(8, 8), gamma=GAMMA, tau=TAU, init_alpha=0.5)
    state = agent.init(jax.random.PRNGKey(0))
    batch, key = _batch(), jax.random.PRNGKey(1)
    new_state, metrics = agent.update_critic(state, batch, key)

    b, s = _np(batch), _np(state)
    noise = np.asarray(jax.random.normal(key, (3, ACT)), np.float64)
    next_action, next_log_prob = reference.tanh_gaussian_sample(s.actor, b.next_obs, noise)
    next_q = reference.twin_q(s.target_critic, b.next_obs, next_action).min(0)
    target = b.reward + GAMMA * (1 - b.terminated) * (next_q - 0.5 * next_log_prob)
    q = reference.twin_q(s.critic, b.obs, b.action)
    expected = ((q - target) ** 2).mean(axis=1).sum()
    np.testing.assert_allclose(float(metrics["critic_loss"]), expected, rtol=1e-4)

    def loss_with_next_obs(row, next_obs):
        moved = batch.replace(next_obs=batch.next_obs.at[row].set(next_obs))
        return float(agent.update_critic(state, moved, key)[1]["critic_loss"])

    far = jnp.array([3.0, -3.0, 3.0])
    assert loss_with_next_obs(2, far) == float(metrics["critic_loss"])  # terminal: no bootstrap
    assert loss_with_next_obs(0, far) != float(metrics["critic_loss"])

    moved = jax.tree.map(lambda t, o: (1 - TAU) * t + TAU * o, state.target_critic,
                         new_state.critic)
    jax.tree.map(lambda a, e: np.testing.assert_allclose(a, e, rtol=1e-6, atol=1e-8),
                 new_state.target_critic, moved)


def test_sac_actor_and_temperature_losses_match_numpy():
    agent = make_sac(OBS, ACT, hidden=(8, 8), gamma=GAMMA, tau=TAU, init_alpha=0.5)
    state = agent.init(jax.random.PRNGKey(2))
    batch, key = _batch(), jax.random.PRNGKey(3)
    new_state, metrics = agent.update_actor(state, batch, key)

    b, s = _np(batch), _np(state)
    noise = np.asarray(jax.random.normal(key, (3, ACT)), np.float64)
    action, log_prob = reference.tanh_gaussian_sample(s.actor, b.obs, noise)
    q = reference.twin_q(s.critic, b.obs, action).min(0)
    np.testing.assert_allclose(float(metrics["actor_loss"]), np.mean(0.5 * log_prob - q),
                               rtol=1e-4)
    expected_alpha_loss = -np.mean(np.log(0.5) * (log_prob - ACT))  # target entropy -|A|
    np.testing.assert_allclose(float(metrics["alpha_loss"]), expected_alpha_loss, rtol=1e-4)
    # Adam's first step moves log(alpha) by lr against the gradient's sign.
    grad_sign = np.sign(-np.mean(log_prob - ACT))
    np.testing.assert_allclose(float(new_state.log_alpha), np.log(0.5) - 3e-4 * grad_sign,
                               rtol=1e-5)


def test_td3_smoothed_target_and_losses_match_numpy():
    agent = make_td3(OBS, ACT, hidden=(8, 8), gamma=GAMMA, tau=TAU)
    state = agent.init(jax.random.PRNGKey(4))
    batch, key = _batch(), jax.random.PRNGKey(5)
    _, metrics = agent.update_critic(state, batch, key)

    b, s = _np(batch), _np(state)
    noise = np.clip(0.2 * np.asarray(jax.random.normal(key, (3, ACT)), np.float64), -0.5, 0.5)
    next_action = np.clip(np.tanh(reference.mlp(s.target_actor["params"]["MLP_0"], b.next_obs))
                          + noise, -1, 1)
    next_q = reference.twin_q(s.target_critic, b.next_obs, next_action).min(0)
    target = b.reward + GAMMA * (1 - b.terminated) * next_q
    q = reference.twin_q(s.critic, b.obs, b.action)
    np.testing.assert_allclose(float(metrics["critic_loss"]),
                               ((q - target) ** 2).mean(axis=1).sum(), rtol=1e-4)

    _, metrics = agent.update_actor(state, batch, key)
    action = np.tanh(reference.mlp(s.actor["params"]["MLP_0"], b.obs))
    q1 = reference.twin_q(s.critic, b.obs, action)[0]
    np.testing.assert_allclose(float(metrics["actor_loss"]), -q1.mean(), rtol=1e-4)


def test_td3_exploration_noise_is_clipped_to_the_action_box():
    agent = make_td3(OBS, ACT, hidden=(8,), explore_noise=5.0)
    state = agent.init(jax.random.PRNGKey(6))
    actions = agent.explore(state, jnp.zeros((1000, OBS)), jax.random.PRNGKey(7))
    assert float(jnp.max(jnp.abs(actions))) <= 1.0


def _learned(argv: list[str], learn_steps: int = 12):
    """Toy-env state and metrics after a 12-step warm-up and ``learn_steps`` of learning."""
    cfg = config.parse([*argv, "steps=24", "train.warmup=12", "train.batch_size=8",
                        "train.hidden_size=8", "eval.every=12", "eval.episodes=1", "out=unused"])
    trainer = toy_trainer(cfg.program)
    params = member_params(expand(cfg.program, cfg.run.seed))
    state = jax.jit(jax.vmap(trainer.init))(params)
    state, _ = compile_members(trainer.warmup, 12)(state, params)
    return compile_members(trainer.learn, learn_steps)(state, params)


def _adam_counts(algo: str, learn_steps: int) -> tuple[int, int]:
    state, _ = _learned([f"algo={algo}"], learn_steps)
    count = lambda opt_state: int(opt_state[0].count[0])
    return count(state.agent.actor_opt), count(state.agent.critic_opt)


def test_td3_updates_the_actor_every_second_step():
    assert _adam_counts("td3_ct", 6) == (3, 6)


def test_sac_updates_the_actor_every_step():
    assert _adam_counts("sac_ct", 6) == (6, 6)


def test_a_program_without_ct_members_leaves_out_the_discriminator_and_learns_the_same():
    plain_state, plain = _learned(["algo=sac"])
    mixed_state, mixed = _learned(["sweep.algo=[sac,sac_ct]"])
    assert "disc_loss" not in plain and "disc_loss" in mixed
    assert float(mixed["eps_mean"][1]) > 0 and float(mixed["eps_mean"][0]) == 0
    first_member = lambda tree: jax.tree.map(lambda x: np.asarray(x)[:1], tree)
    jax.tree.map(lambda a, b: np.testing.assert_allclose(a, b, rtol=1e-5, atol=1e-6),
                 plain_state.agent, first_member(mixed_state.agent))
    # the discriminator of a program without c.t. members is never trained
    jax.tree.map(np.testing.assert_array_equal, plain_state.mixing.disc_opt[0].count, 0)
