"""Shared fixtures: a persistent compilation cache and a tiny pure-JAX env for loop tests."""

from __future__ import annotations

import os
import tempfile

import jax
import jax.numpy as jnp
import pytest

from ctjax import runner, trainer
from ctjax.config import Config
from ctjax.train import main
from ctjax.tasks.interface import Env, EnvState, StepOutput, autoreset

# Tests run few steps, so XLA's CPU backend need not optimise much: optimisation level 0, and
# fusions compiled by the older loop emitters, which compile MJX several times faster and run
# it faster too. Set before any backend starts (pytest configures before it collects);
# subprocesses of the tests inherit it. XLA stops at a flag it does not know, so a jax that
# drops either fails here first. The GPU group (``-m gpu``) runs on the device's newer jax and
# leaves XLA's flags alone.
OLDER_FUSION_EMITTERS = "--xla_cpu_use_fusion_emitters=false"


def pytest_configure(config):
    if config.option.markexpr == "gpu":
        return
    os.environ["XLA_FLAGS"] = " ".join(filter(None, [os.environ.get("XLA_FLAGS"),
                                                     "--xla_backend_optimization_level=0",
                                                     OLDER_FUSION_EMITTERS]))


# Tests that build the same program (same env, shapes and settings; seeds are data) share its
# compiled form across tests and xdist workers instead of compiling MJX again.
CACHE = os.path.join(tempfile.gettempdir(), "ctjax-test-compilation-cache")
jax.config.update("jax_compilation_cache_dir", CACHE)
jax.config.update("jax_persistent_cache_min_compile_time_secs", 1.0)
jax.config.update("jax_persistent_cache_min_entry_size_bytes", 0)

# The settings of every tiny end-to-end run: small networks, a short warm-up, two learning
# chunks, and episodes cut at 20 steps so that evaluating a barely trained policy stays cheap.
TINY = ["steps=120", "train.warmup=40", "eval.every=40", "train.batch_size=16",
        "train.hidden_size=16", "eval.episodes=2", "physics.episode_length=20"]


def override(argv: list[str], *changes: str) -> list[str]:
    """``argv`` with the keys of ``changes`` set to theirs (a key may be given once)."""
    keys = {change.partition("=")[0] for change in changes}
    return [arg for arg in argv if arg.partition("=")[0] not in keys] + list(changes)


def toy_env(obs_size: int = 3, action_size: int = 2, episode_length: int = 7,
            start: float = 0.1, alive_bonus: float = 0.0, drift: float = 0.0) -> Env:
    """A point that the action pushes, starting within ``start`` of the origin; it 'falls'
    (terminates) when it leaves the unit box. Its reward is ``alive_bonus`` less the squared
    distance from the origin. With ``drift`` > 0 the origin is unstable: the point moves
    ``drift`` times its position further out every step unless pushed back."""
    def reset(key):
        obs = jax.random.uniform(key, (obs_size,), minval=-start, maxval=start)
        zero = jnp.zeros((), jnp.int32)
        return EnvState(physics=obs, obs=obs, t=zero, episode_return=jnp.zeros(()),
                        nonfinite=zero, overflow=zero)

    def advance(state, action):
        push = jnp.zeros(obs_size).at[:action_size].set(action)
        next_obs = (1 + drift) * state.obs + 0.3 * push
        reward = alive_bonus - jnp.sum(jnp.square(next_obs))
        terminated = jnp.any(jnp.abs(next_obs) > 1.0)
        truncated = ~terminated & (state.t + 1 >= episode_length)
        returned = state.episode_return + reward
        new = EnvState(physics=next_obs, obs=next_obs, t=state.t + 1, episode_return=returned,
                       nonfinite=state.nonfinite, overflow=state.overflow)
        out = StepOutput(next_obs=next_obs, reward=reward, terminated=terminated,
                         truncated=truncated, finite=jnp.array(True),
                         episode_return=jnp.where(terminated | truncated, returned, 0.0))
        return new, out

    return Env(name="toy", obs_size=obs_size, action_size=action_size,
               episode_length=episode_length, reset=reset, advance=advance,
               step=autoreset(reset, advance))


def toy_trainer(cfg):
    """``trainer.make_trainer`` on the toy env, for programs without MJX."""
    return trainer.make_trainer(cfg, env=toy_env())


TOY = toy_env()  # one env object, so that runs of the same program share its compiles


def toy_run(argv: list[str], progress=None) -> int:
    """A whole run on the toy env through ``ctjax.run``, as the command line runs it; 0 when
    it finished or stopped as asked."""
    runner.run(Config.parse(argv), progress, env=TOY)
    return 0


@pytest.fixture(scope="session")
def hopper_run(tmp_path_factory):
    """One finished tiny run (hopper, sac_ct, seeds=2, seed=0), checkpointed every chunk."""
    out = tmp_path_factory.mktemp("hopper") / "run"
    argv = [*TINY, "env=hopper", "algo=sac_ct", "seeds=2", "checkpoint.every=40", f"out={out}"]
    assert main(argv) == 0
    return out, argv


@pytest.fixture
def tiny_args(tmp_path):
    """Returns ``f(*overrides) -> argv`` for a tiny run writing under a fresh directory."""
    def make(*overrides, out="run"):
        return override([*TINY, f"out={tmp_path / out}"], *overrides)
    return make
