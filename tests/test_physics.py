"""physics.impl: which implementation runs, MuJoCo Warp's capacity, and its overflow count.

MuJoCo Warp also runs on a CPU (slowly), so the Warp tests here run its real kernels, checked
against MJX's JAX physics, an independent implementation of the same model."""

import json
from pathlib import Path
from types import SimpleNamespace

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from ctjax import config
from ctjax.tasks import make_env, physics

MEASURED = Path(__file__).parents[1] / "experiments/results/warp-capacity/capacity.json"
WARP = pytest.mark.skipif(not physics.warp_installed(), reason="needs warp-lang")
# The Warp tests share one worker, so that MuJoCo Warp compiles its kernels once.
WARP_GROUP = pytest.mark.xdist_group("warp")


@pytest.mark.parametrize("task, members, backend, has_warp, expected", [
    ("gym/ant", 20, "gpu", True, "warp"), ("hopper", 20, "gpu", True, "warp"),
    ("ant", 20, "gpu", True, "jax"),  # Warp's learning step is slower on Brax's ant
    # at 90 members Warp is less than 1.3x faster on Brax's tasks, far faster on Gymnasium's
    ("hopper", 90, "gpu", True, "jax"), ("gym/hopper", 90, "gpu", True, "warp"),
    ("gym/ant", 20, "gpu", False, "jax"), ("gym/ant", 20, "cpu", True, "jax"),
    ("gym/ant", 20, "tpu", True, "jax")])
def test_auto_takes_warp_only_on_a_gpu_with_warp_lang_where_it_is_faster(
        task, members, backend, has_warp, expected):
    assert physics.resolve("auto", task, backend, has_warp, members=members) == expected


def test_auto_is_jax_on_this_cpu_and_a_named_impl_is_kept():
    assert physics.resolve("auto", "hopper") == "jax"
    assert physics.resolve("jax", "hopper", "gpu", True) == "jax"
    assert physics.resolve("warp", "ant", "cpu", True) == "warp"


def test_warp_without_warp_lang_is_a_one_line_error():
    with pytest.raises(physics.PhysicsError, match="needs warp-lang") as error:
        physics.resolve("warp", "hopper", "gpu", has_warp=False)
    assert "\n" not in str(error.value)


def test_the_config_key_takes_the_three_impls_and_refuses_others():
    assert config.parse(["out=x"]).program.physics.impl == "auto"
    for impl in ("jax", "warp"):
        assert config.parse([f"physics.impl={impl}", "out=x"]).program.physics.impl == impl
    with pytest.raises(config.ConfigError, match="allowed: auto, jax, warp"):
        config.parse(["physics.impl=cuda", "out=x"])


def test_capacity_scales_the_contacts_by_the_worlds_and_keeps_rows_per_world():
    one, many = physics.capacity("gym/ant", 1), physics.capacity("gym/ant", 90)
    contacts, rows = physics.CAPACITY["gym/ant"]
    assert many.naconmax == 90 * one.naconmax == 90 * contacts * physics.MARGIN
    assert many.njmax == one.njmax >= rows * physics.MARGIN


def test_every_task_has_a_capacity_above_its_measured_maxima():
    measured = {row["task"]: row for row in json.loads(MEASURED.read_text())["rows"]}
    assert set(measured) == set(physics.CAPACITY)
    for task, (contacts, rows) in physics.CAPACITY.items():
        assert contacts >= measured[task]["contacts_max"] and rows >= measured[task]["rows_max"]


@pytest.mark.parametrize("bits, expected", [
    (0, False),
    (1 << 9 | 1 << 10, False),  # the solver's iteration limits: not a capacity
    (1 << 0, True),  # constraint rows past njmax
    (1 << 3, True),  # contacts past naconmax
])
def test_only_capacity_bits_count_as_an_overflow(bits, expected):
    data = SimpleNamespace(_impl=SimpleNamespace(overflow=jnp.asarray([bits, 0])))
    assert physics.overflowed(data).tolist() == [expected, False]


def test_jax_data_never_overflows():
    assert not physics.overflowed(SimpleNamespace(_impl=SimpleNamespace()))


@WARP
@WARP_GROUP
def test_a_warp_step_matches_the_jax_step_and_counts_no_overflow():
    worlds, keys = 4, jax.random.split(jax.random.PRNGKey(0), 4)
    results = {}
    for impl in ("jax", "warp"):
        env = make_env("hopper", impl=impl, worlds=worlds)
        state = jax.vmap(env.reset)(keys)
        actions = jax.random.uniform(jax.random.PRNGKey(1), (worlds, env.action_size),
                                     minval=-1, maxval=1)
        step = jax.jit(jax.vmap(env.advance))
        for _ in range(3):
            state, out = step(state, actions)
        results[impl] = jax.device_get((state, out))
    (jax_state, jax_out), (warp_state, warp_out) = results["jax"], results["warp"]
    np.testing.assert_allclose(warp_state.physics.qpos, jax_state.physics.qpos, atol=1e-5)
    np.testing.assert_allclose(warp_out.reward, jax_out.reward, atol=1e-4)
    assert warp_state.overflow.tolist() == [0] * worlds


@WARP
@WARP_GROUP
def test_a_capacity_sized_for_fewer_worlds_than_step_is_counted_not_skipped():
    """Sized for one world and stepped with eight, the hoppers' feet on the floor need more
    contacts than MuJoCo Warp holds: every world's step is counted as an overflow."""
    env = make_env("hopper", impl="warp", worlds=1)
    state = jax.vmap(env.reset)(jax.random.split(jax.random.PRNGKey(0), 8))
    state, _ = jax.jit(jax.vmap(env.step))(state, jnp.zeros((8, env.action_size)),
                                           jax.random.split(jax.random.PRNGKey(2), 8))
    assert state.overflow.tolist() == [1] * 8
