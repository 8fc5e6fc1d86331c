"""MuJoCo Warp on a CUDA GPU: both task families train under it, one step agrees with MJX's
JAX physics, and a checkpoint crosses between the two. A marked group (``pytest -m gpu``)
that CI, which has no GPU, leaves out; its output on the device is committed under
``experiments/results/warp-physics/``."""

import json

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from ctjax.tasks import make_env
from ctjax.train import main

pytestmark = [pytest.mark.gpu,
              pytest.mark.skipif(jax.default_backend() != "gpu", reason="needs a CUDA GPU")]

TINY = ["steps=120", "train.warmup=40", "eval.every=40", "train.batch_size=16",
        "train.hidden_size=16", "eval.episodes=2", "physics.episode_length=20"]


@pytest.mark.parametrize("env", ["hopper", "cheetah", "gym/hopper", "gym/ant"])
def test_both_families_train_under_warp_by_default(tmp_path, env):
    """``physics.impl=auto`` takes Warp for these tasks on a GPU."""
    assert main([*TINY, f"env={env}", "seeds=2", f"out={tmp_path}"]) == 0
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert json.loads((tmp_path / "config.json").read_text())["physics.impl"] == "warp"
    assert summary["physics"]["impl"] == "warp" and summary["finished"]
    assert summary["overflow"] == {"train_steps": 0, "eval_steps": 0}
    assert "warp-lang" in summary["versions"]


@pytest.mark.parametrize("name", ["hopper", "walker", "ant", "gym/hopper"])
def test_a_warp_step_agrees_with_the_jax_step_where_both_solvers_converge(name):
    """At 50 solver iterations, where each implementation's solver has converged: at Brax's
    cheap settings, (2, 6) or (1, 4), the two solvers stop at different iterates (walker's
    qpos then differ by up to 6e-3 after one step)."""
    worlds = 16
    keys = jax.random.split(jax.random.PRNGKey(0), worlds)
    actions = jax.random.uniform(jax.random.PRNGKey(1), (worlds, 8), minval=-1, maxval=1)
    qpos = {}
    for impl in ("jax", "warp"):
        env = make_env(name, 50, 50, impl=impl, worlds=worlds)
        state = jax.jit(jax.vmap(env.reset))(keys)
        state, out = jax.jit(jax.vmap(env.advance))(state, actions[:, :env.action_size])
        assert bool(jnp.all(out.finite)) and int(state.overflow.sum()) == 0
        qpos[impl] = np.asarray(state.physics.qpos)
    np.testing.assert_allclose(qpos["warp"], qpos["jax"], atol=1e-3)


@pytest.mark.parametrize("first, second", [("warp", "jax"), ("jax", "warp")])
def test_a_checkpoint_resumes_under_the_other_impl(tmp_path, first, second):
    out = tmp_path / "run"
    base = [*TINY, "env=hopper", "seeds=2", f"out={out}", "checkpoint.every=40"]
    assert main([*base, f"physics.impl={first}", "stop_after=80"]) == 0
    assert main([f"resume={out}", f"physics.impl={second}"]) == 0
    summary = json.loads((out / "summary.json").read_text())
    assert summary["finished"] and summary["physics"]["impl"] == second
