"""Config resolution and member expansion (no compilation)."""

import numpy as np

from ctjax import config
from ctjax.members import expand, member_params


def test_aliases_and_solver_defaults_are_resolved_once():
    ant = config.parse(["env=ant", "out=x"])
    cheetah = config.parse(["env=halfcheetah", "out=x", "physics.ls_iterations=9"])
    assert (ant.env, ant.physics.iterations, ant.physics.ls_iterations) == ("ant", 1, 4)
    assert (cheetah.env, cheetah.physics.iterations, cheetah.physics.ls_iterations) == (
        "cheetah", 2, 9)


def test_sweeps_make_variants_times_seeds_members():
    cfg = config.parse(["sweep.algo=[sac,sac_ct]", "sweep.ct.tolerance=[0.05,0.1]", "seeds=3",
                        "seed=10", "out=x"])
    members = expand(cfg)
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
    params = member_params(expand(cfg))
    np.testing.assert_array_equal(params.mixing.random_pairs, [False, False, True, True])
    np.testing.assert_array_equal(params.mixing.uniform_ratio, [False, True, False, True])
    assert not params.mixing.tune_beta.any() and np.allclose(params.mixing.beta, 0.3)


def test_flattened_config_lists_every_key_and_the_sweep():
    flat = config.flatten(config.parse(["sweep.ct.beta=[0.3,0.7]", "out=x"]))
    assert flat["sweep.ct.beta"] == [0.3, 0.7] and flat["train.batch_size"] == 256
    assert set(config.LEAVES) <= set(flat)
