"""The Gymnasium family (``env=gym/...``) against Gymnasium's own v4 tasks on CPU MuJoCo: one
step from 200 of Gymnasium's states, the reset distributions, the healthy ranges, and a whole
tiny run."""

import json
from functools import lru_cache

import jax
import numpy as np
import pytest
from scipy import stats

from ctjax.tasks import gym as gym_tasks
from ctjax.tasks import gym_check
from ctjax.train import main

NAMES = ("hopper", "walker", "ant", "cheetah")
ONE_WORKER_EACH = [pytest.param(name, marks=pytest.mark.xdist_group(f"gym-{name}"))
                   for name in NAMES]


@lru_cache(maxsize=None)
def errors(name):
    return gym_check.one_step_errors(name, count=200, seed=0)


@pytest.mark.parametrize("name", [p for p in ONE_WORKER_EACH if p.values[0] != "ant"])
def test_one_step_from_gymnasiums_states_gives_its_observation_reward_and_termination(name):
    # float32 MJX against float64 MuJoCo: the largest observation error seen was 2.1e-4
    # (cheetah; hopper 4.8e-6), the largest reward error 5e-6. A wrong frame skip, reward
    # weight, observation slice or reset of the warm start is off by far more.
    found = errors(name)
    assert found["finite"].all()
    assert found["obs"].max() < 1e-3 and np.median(found["obs"]) < 1e-4
    assert found["reward"].max() < 1e-3
    assert found["terminated_agrees"].all()


@pytest.mark.xdist_group("gym-ant")
def test_ant_steps_as_gymnasiums_once_both_have_elliptic_friction_cones():
    # Under the XML's pyramidal friction cone the ant differs from Gymnasium in about half of
    # its states, by up to about 1 in the velocities: MJX gives a capsule-plane contact at
    # the capsule's second end the plane's own tangent axes where MuJoCo aligns them with the
    # capsule, which turns the friction pyramid (`python -m ctjax.tasks.gym_check ant`, the
    # committed gym-fidelity table). With elliptic cones on both sides, where the tangent axes
    # do not matter, nearly every state agrees.
    found = gym_check.one_step_errors("ant", count=200, seed=0, cone="elliptic")
    assert found["finite"].all() and found["terminated_agrees"].all()
    assert np.mean(found["obs"] < 1e-3) >= 0.98 and np.median(found["reward"]) < 1e-4


def _gymnasium_resets(name, count):
    """``(qpos and qvel, observation)`` of Gymnasium's resets with seeds 0, 1, ..."""
    env = gym_check.gymnasium_env(name)
    data, states, observations = env.unwrapped.data, [], []
    for seed in range(count):
        obs, _ = env.reset(seed=seed)
        states.append(np.concatenate([data.qpos, data.qvel]))
        observations.append(obs)
    return np.array(states), np.array(observations)


@pytest.mark.parametrize("name", ONE_WORKER_EACH)
def test_resets_draw_from_gymnasiums_distribution_and_observe_as_it_does(name):
    count = 400
    env = gym_tasks.make_env(name)
    started = jax.vmap(env.reset)(jax.random.split(jax.random.PRNGKey(0), count))
    ours = np.concatenate([started.physics.qpos, started.physics.qvel], axis=1)
    theirs, observed = _gymnasium_resets(name, count)
    assert ours.shape == theirs.shape and started.obs.shape == observed.shape
    # Kolmogorov-Smirnov per coordinate, Bonferroni over the coordinates at 1%: the same law
    # passes, a reset noise off by a factor of 2 or uniform for normal fails.
    p_values = [stats.ks_2samp(ours[:, i], theirs[:, i]).pvalue for i in range(ours.shape[1])]
    assert min(p_values) > 0.01 / ours.shape[1], p_values
    nq = len(started.physics.qpos[0])
    task = gym_tasks.TASKS[name]
    mine = np.stack([gym_tasks.observe(task, s[:nq], s[nq:]) for s in theirs[:20]])
    np.testing.assert_allclose(mine, observed[:20], rtol=1e-6, atol=1e-7)


HEALTHY_EDGES = {  # (qpos index, values just inside and just outside the healthy range)
    "hopper": [(1, 0.7 + 1e-4, 0.7 - 1e-4), (2, 0.2 - 1e-4, 0.2 + 1e-4),
               (2, -0.2 + 1e-4, -0.2 - 1e-4)],
    "walker": [(1, 0.8 + 1e-4, 0.8 - 1e-4), (1, 2.0 - 1e-4, 2.0 + 1e-4),
               (2, 1.0 - 1e-4, 1.0 + 1e-4), (2, -1.0 + 1e-4, -1.0 - 1e-4)],
    "ant": [(2, 0.2 + 1e-4, 0.2 - 1e-4), (2, 1.0 - 1e-4, 1.0 + 1e-4)],
}


@pytest.mark.parametrize("name", sorted(HEALTHY_EDGES))
def test_states_just_inside_and_outside_the_healthy_ranges_get_gymnasiums_flags(name):
    env = gym_check.gymnasium_env(name)
    task, gym = gym_tasks.TASKS[name], env.unwrapped
    env.reset(seed=0)
    cases = [(index, value) for index, inside, outside in HEALTHY_EDGES[name]
             for value in (inside, outside)]
    if name == "hopper":  # the state range: a velocity just outside (-100, 100)
        cases += [(len(gym.data.qpos) + 3, 99.9), (len(gym.data.qpos) + 3, 100.1)]
    flags = []
    for index, value in cases:
        state = np.concatenate([gym.init_qpos, gym.init_qvel])
        state[index] = value
        qpos, qvel = state[:gym.model.nq], state[gym.model.nq:]
        gym.set_state(qpos, qvel)
        flags.append((bool(gym.terminated), bool(~task.healthy(qpos, qvel))))
    theirs, ours = zip(*flags)
    assert ours == theirs and theirs == tuple([False, True] * (len(cases) // 2))


@pytest.mark.xdist_group("gym-cheetah")
def test_a_sweep_with_continuous_transitions_runs_on_a_gymnasium_task(tiny_args, tmp_path):
    # cheetah: the family's one Euler task, whose programs compile fastest
    assert main(tiny_args("env=gym/cheetah", "sweep.algo=[sac,sac_ct]")) == 0
    summary = json.loads((tmp_path / "run" / "summary.json").read_text())
    assert summary["env"] == "gym/cheetah" and summary["finished"]
    assert set(summary["variants"]) == {"sac", "sac_ct"}
    assert all(np.isfinite(row["return_mean"]) for row in summary["final"])
