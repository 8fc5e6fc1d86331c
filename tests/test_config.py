"""Config resolution and member expansion (no compilation)."""

import re

import numpy as np
import pytest

from ctjax import config, overrides, schedule
from ctjax.members import expand, member_params
from tests.conftest import override


def test_aliases_and_solver_defaults_are_resolved_once():
    ant = config.parse(["env=ant", "out=x"])
    cheetah = config.parse(["env=halfcheetah", "out=x", "physics.ls_iterations=9"])
    physics = ant.program.physics
    assert (ant.program.env, physics.iterations, physics.ls_iterations) == ("ant", 1, 4)
    assert (cheetah.program.env, cheetah.program.physics.iterations,
            cheetah.program.physics.ls_iterations) == (
        "cheetah", 2, 9)


def test_sweeps_make_variants_times_seeds_members():
    cfg = config.parse(["sweep.algo=[sac,sac_ct]", "sweep.ct.tolerance=[0.05,0.1]", "seeds=3",
                        "seed=10", "out=x"])
    members = expand(cfg.program, cfg.run.seed)
    assert [m.variant for m in members[::3]] == [
        "sac[ct.tolerance=0.05]", "sac[ct.tolerance=0.1]",
        "sac_ct[ct.tolerance=0.05]", "sac_ct[ct.tolerance=0.1]"]
    assert [m.seed for m in members] == [10, 11, 12] * 4
    params = member_params(members)
    np.testing.assert_array_equal(params.mixing.enabled, [False] * 6 + [True] * 6)
    np.testing.assert_allclose(params.mixing.tolerance, ([0.05] * 3 + [0.1] * 3) * 2)


def test_ablation_settings_become_member_flags():
    cfg = config.parse(["sweep.ct.pairs=[consecutive,random]", "sweep.ct.ratio=[beta,uniform]",
                        "ct.tune_beta=false", "ct.beta=0.3", "out=x"])
    params = member_params(expand(cfg.program, cfg.run.seed))
    np.testing.assert_array_equal(params.mixing.random_pairs, [False, False, True, True])
    np.testing.assert_array_equal(params.mixing.uniform_ratio, [False, True, False, True])
    assert not params.mixing.tune_beta.any() and np.allclose(params.mixing.beta, 0.3)


def test_flattened_config_lists_every_key_and_the_swept_variants():
    flat = config.flatten(config.parse(["sweep.ct.beta=[0.3,0.7]", "out=x"]))
    assert flat["variants"] == ["sac_ct[ct.beta=0.3]", "sac_ct[ct.beta=0.7]"]
    assert flat["train.batch_size"] == 256 and "resume" not in flat and "stop_after" not in flat


def test_listed_variants_keep_their_order_and_settings():
    cfg = config.parse(["variants=[sac,sac_ct[ct.tune_beta=false,ct.beta=0.3],"
                        "sac_ct[ct.pairs=random]]", "seeds=2", "out=x"])
    assert cfg.program.labels == ("sac", "sac_ct[ct.tune_beta=false ct.beta=0.3]",
                            "sac_ct[ct.pairs=random]")
    params = member_params(expand(cfg.program, cfg.run.seed))
    np.testing.assert_array_equal(params.mixing.enabled, [False] * 2 + [True] * 4)
    np.testing.assert_array_equal(params.mixing.tune_beta, [True] * 2 + [False] * 2 + [True] * 2)
    np.testing.assert_allclose(params.mixing.beta, [1.0] * 2 + [0.3] * 2 + [1.0] * 2)
    np.testing.assert_array_equal(params.mixing.random_pairs, [False] * 4 + [True] * 2)


def test_variants_survive_the_saved_config():
    cfg = config.parse(["variants=[td3,td3_ct[ct.ratio=uniform ct.tolerance=0.2]]", "out=x"])
    again = config.parse([overrides.as_override(k, v) for k, v in config.flatten(cfg).items()])
    assert again == cfg


@pytest.mark.parametrize("argv, message", [
    (["variants=[sac,sac]"], "lists sac twice"),
    (["variants=[sac,sac_ct]", "sweep.ct.beta=[0.3,0.5]"], "cannot be combined"),
    (["variants=[sac_ct[ct.lr=1]]"], "'ct.lr=1' is not allowed"),
    (["variants=[sac,td3]"], "mix learners"),
    (["variants=[sac_ct[ct.beta=2]]"], "ct.beta=2.0 must be in (0, 1]"),
    (["eval.final_window=50", "steps=10000"], "reaches back into the warm-up"),
    (["algo=td3", "eval.final_window=2", "eval.final_every=999"],
     "not a multiple of td3.policy_delay=2"),
])
def test_bad_variants_and_windows_are_refused(argv, message):
    with pytest.raises(config.ConfigError, match=re.escape(message)):
        config.parse([*argv, "out=x"])


@pytest.mark.parametrize("warmup, steps, every, window, expected", [
    (5000, 20000, 5000, 1, [10000, 15000, 20000]),
    (256, 12000, 5000, 3, [5000, 10000, 11000, 11500, 12000]),
    (1000, 3000, 5000, 1, [3000]),
])
def test_evaluations_fall_on_multiples_of_every_from_step_zero_and_close_with_the_window(
        warmup, steps, every, window, expected):
    cfg = config.parse([f"train.warmup={warmup}", f"steps={steps}", f"eval.every={every}",
                        f"eval.final_window={window}", "eval.final_every=500", "out=x"])
    assert schedule.evaluation_steps(cfg.program) == expected
    segments = schedule.schedule(cfg.program)
    assert segments[0] == ("warmup", warmup, warmup)
    assert [end for _, _, end in segments[1:]] == expected
    assert sum(length for _, length, _ in segments) == steps


def test_what_only_the_run_uses_leaves_the_program_unchanged():
    base = ["env=ant", "seeds=2", "steps=20000"]
    program = config.parse([*base, "out=a"]).program
    for run_only in (["out=b"], ["out=a", "seed=7"], ["out=a", "checkpoint.every=1000"],
                     ["out=a", "stop_after=5000", "time_limit=60"]):
        assert config.parse(override(base, *run_only)).program == program
    for shaping in (["seeds=3"], ["ct.tolerance=0.2"], ["train.batch_size=128"]):
        assert config.parse(override([*base, "out=a"], *shaping)).program != program


def test_the_saved_config_leaves_out_how_one_call_ran():
    flat = config.flatten(config.parse(["out=x", "stop_after=100", "time_limit=5", "seed=3"]))
    assert flat["seed"] == 3 and flat["out"] == "x"
    assert not {"stop_after", "time_limit", "resume"} & set(flat)


@pytest.mark.parametrize("key, near", [("lr", "sac.lr, td3.lr"), ("tolerance", "ct.tolerance"),
                                       ("trian.warmup", "train.warmup"), ("xyz", None)])
def test_an_unknown_key_names_the_nearest_keys(key, near):
    with pytest.raises(config.ConfigError) as error:
        config.parse([f"{key}=1", "out=x"])
    message = str(error.value)
    assert message.startswith(f"unknown key {key!r}") and "--help" in message
    assert (f"did you mean {near}" in message) if near else "did you mean" not in message
