"""Whole-program behaviour: member independence (MJX hopper, and the toy env for another
member count) and learning (a toy task that a random policy fails)."""

import csv

import numpy as np
import pytest

from ctjax import runner
from ctjax.config import Config
from ctjax.train import main
from tests.conftest import toy_env, toy_run

def _rows(path):
    with open(path, newline="") as file:
        return list(csv.DictReader(file))


def _by_seed(rows, seed):
    keep = ("step", "seed", "variant", "return_mean", "return_std")
    return [{k: r[k] for k in keep} for r in rows if r["seed"] == str(seed)]


@pytest.mark.xdist_group("hopper_run")
def test_a_member_depends_only_on_its_seed(hopper_run, tiny_args, tmp_path):
    assert main(tiny_args("env=hopper", "algo=sac_ct", "seeds=2", "seed=1", out="b")) == 0
    first = _by_seed(_rows(hopper_run[0] / "eval.csv"), 1)  # member 1 of seeds 0, 1
    second = _by_seed(_rows(tmp_path / "b" / "eval.csv"), 1)  # member 0 of seeds 1, 2
    assert first == second and len(first) == 2


def test_another_member_count_agrees_at_the_first_evaluation(tiny_args, tmp_path):
    # The toy env: the question is the members' vmap, not the physics, and a one-member hopper
    # run would compile every MJX program afresh.
    for name, seeds, seed in [("pair", "seeds=2", "seed=0"), ("solo", "seeds=1", "seed=1")]:
        assert toy_run(tiny_args("algo=sac_ct", seeds, seed, "steps=80", out=name)) == 0
    pair = _rows(tmp_path / "pair" / "eval.csv")
    zero, one = (float(_by_seed(pair, s)[0]["return_mean"]) for s in (0, 1))  # members 0, 1
    solo = _by_seed(_rows(tmp_path / "solo" / "eval.csv"), 1)  # member 0 of one
    assert len(solo) == 1 and zero != one
    np.testing.assert_allclose(float(solo[0]["return_mean"]), one, rtol=1e-3, atol=1e-6)


def test_sac_and_sac_ct_learn_to_hold_a_point_that_drifts_away(tmp_path):
    # An unstable toy task: the point moves further out every step unless pushed back, so
    # that both a random policy and one that does nothing leave the box within a few steps
    # (a return of about 1-4 of at most 20), and only a learned one holds it.
    env = toy_env(obs_size=2, episode_length=20, start=0.5, alive_bonus=1.0, drift=0.3)
    argv = ["sweep.algo=[sac,sac_ct]", "seeds=2", "steps=2000", "train.warmup=500",
            "eval.every=500", "train.batch_size=64", "train.hidden_size=32",
            "eval.episodes=4", f"out={tmp_path / 'learn'}"]
    runner.run(Config.parse(argv), env=env)
    train = _rows(tmp_path / "learn" / "train.csv")
    random_returns = [float(r["train_return"]) for r in train if r["phase"] == "warmup"]
    assert len(random_returns) == 4 and max(random_returns) < 2  # one row per member
    final = [r for r in _rows(tmp_path / "learn" / "eval.csv") if r["step"] == "2000"]
    assert sorted(r["variant"] for r in final) == ["sac", "sac", "sac_ct", "sac_ct"]
    assert all(float(r["return_mean"]) > 15 for r in final), final
