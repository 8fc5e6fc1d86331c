"""train.updates=per_episode and protocol=authors: the authors' update schedule inside the
compiled program. A member that ends an episode of L steps owes L updates and pays them before
it steps again; the schedule is checked against a plain Python loop, per member, and across a
resume."""

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from ctjax import config
from ctjax.members import expand, member_params
from ctjax.tasks.interface import Env, autoreset, finish_step, initial_state
from ctjax.trainer import compile_members, make_trainer
from tests.conftest import toy_env, toy_run

EPISODE = 5
SMALL = ["train.batch_size=8", "train.hidden_size=8", "eval.episodes=2", "eval.every=40",
         "steps=160", "physics.episode_length=20"]


def counting_env(episode: int = EPISODE) -> Env:
    """Every episode is ``episode`` steps long, whatever the actions: a fixed schedule."""
    def reset(key):
        return initial_state(jnp.zeros(()), jax.random.uniform(key, (3,)))

    def advance(state, action):
        obs = state.obs + 0.01 * jnp.sum(action)
        state, out = finish_step(state, state.physics, obs, -jnp.sum(obs ** 2),
                                 jnp.array(False), jnp.array(True), jnp.array(False), episode)
        return state, out

    return Env(name="count", obs_size=3, action_size=2, episode_length=episode, reset=reset,
               advance=advance, step=autoreset(reset, advance))


def _program(argv, env):
    parsed = config.parse([*argv, "out=unused"])
    cfg = parsed.program
    trainer = make_trainer(cfg, env=env)
    params = member_params(expand(cfg, parsed.run.seed))
    state = jax.jit(jax.vmap(trainer.init))(params)
    return cfg, trainer, params, state


def _chunks(argv, env, chunks=4, length=40):
    cfg, trainer, params, state = _program(argv, env)
    learn = compile_members(trainer.learn, length)
    ends = []
    for _ in range(chunks):
        state, metrics = learn(state, params)
        ends.append(jax.device_get((state.step, state.updates, state.owed, state.env.t,
                                    metrics["updates"])))
    return ends


def python_schedule(chunks: int, length: int, episode: int):
    """The schedule as a plain loop: each iteration pays one owed update, else takes an env
    step; an episode's end adds its length to what is owed."""
    step = updates = owed = t = 0
    ends = []
    for _ in range(chunks):
        target, made = step + length, 0
        while step < target:
            if owed:
                updates, owed, made = updates + 1, owed - 1, made + 1
            else:
                step, t = step + 1, t + 1
                if t == episode:
                    owed, t = owed + episode, 0
        ends.append((step, updates, owed, t, made))
    return ends


def test_the_authors_preset_sets_its_three_settings_and_keys_beside_it_win():
    cfg = config.parse(["protocol=authors", "out=x"]).program
    assert (cfg.train.warmup, cfg.train.updates, cfg.train.hidden_layers) == (0, "per_episode", 3)
    cfg = config.parse(["protocol=authors", "train.hidden_layers=2", "out=x"]).program
    assert cfg.train.hidden_layers == 2


@pytest.mark.parametrize("algo", ["sac_ct", "td3_ct"])
def test_the_compiled_schedule_is_the_python_loop_s(algo):
    argv = [f"algo={algo}", "protocol=authors", "seeds=2", *SMALL]
    got = _chunks(argv, counting_env())
    for chunk, expected in zip(got, python_schedule(4, 40, EPISODE)):
        for member in range(2):
            assert tuple(int(np.asarray(x)[member]) for x in chunk) == expected


def test_updates_and_owed_add_up_to_the_steps_of_every_ended_episode():
    """With random falls (the toy env ends an episode where the point leaves the box)."""
    for step, updates, owed, t, _ in _chunks(["protocol=authors", "seeds=3", *SMALL],
                                            toy_env(episode_length=7)):
        np.testing.assert_array_equal(updates + owed, step - t)
        assert np.all(step % 40 == 0)


def test_a_member_s_schedule_is_the_same_beside_other_members():
    """The member of seed 1 is second in one program and first in the other."""
    beside_zero = _chunks(["protocol=authors", "seeds=2", "seed=0", *SMALL], toy_env())
    beside_two = _chunks(["protocol=authors", "seeds=2", "seed=1", *SMALL], toy_env())
    for one, other in zip(beside_zero, beside_two):
        assert [int(np.asarray(x)[1]) for x in one] == [int(np.asarray(x)[0]) for x in other]


def test_per_step_updates_once_per_env_step():
    """The learning chunks alone (no warm-up program ran): one update per env step."""
    for step, updates, owed, t, made in _chunks(["seeds=2", "train.warmup=40", *SMALL],
                                               toy_env(), chunks=2):
        np.testing.assert_array_equal(updates, step)
        assert np.all(owed == 0) and np.all(made == 40)


def test_a_run_under_the_authors_protocol_resumes_exactly(tiny_args, tmp_path):
    base = tiny_args("protocol=authors", "seeds=2", "checkpoint.every=40", out="whole")
    assert toy_run(base) == 0
    cut = tiny_args("protocol=authors", "seeds=2", "checkpoint.every=40", "stop_after=80",
                    out="cut")
    assert toy_run(cut) == 0
    assert toy_run([f"resume={tmp_path / 'cut'}"]) == 0
    for name in ("eval.csv", "train.csv"):
        assert (tmp_path / "cut" / name).read_bytes() == (tmp_path / "whole" / name).read_bytes()
