"""Whole-program behaviour: member independence (MJX hopper, and the toy env for another
member count) and learning on hopper."""

import csv
import os
import subprocess
import sys

import numpy as np
import pytest

from ctjax.train import main
from tests.conftest import OLDER_FUSION_EMITTERS, toy_run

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


def test_sac_and_sac_ct_beat_the_random_policy_on_hopper(tmp_path):
    argv = ["env=hopper", "sweep.algo=[sac,sac_ct]", "seeds=1", "steps=4000",
            "train.warmup=1000", "eval.every=1500", "train.batch_size=128",
            "train.hidden_size=64", "eval.episodes=4", f"out={tmp_path / 'learn'}"]
    # 4000 steps run long enough that XLA's optimised code pays for its longer compile: the
    # CLI at the default optimisation level, with only conftest's older fusion emitters.
    env = {**os.environ, "XLA_FLAGS": OLDER_FUSION_EMITTERS}
    subprocess.run([sys.executable, "-m", "ctjax.train", *argv], env=env, check=True,
                   capture_output=True, timeout=600)
    train = _rows(tmp_path / "learn" / "train.csv")
    assert sum(r["phase"] == "warmup" for r in train) == 2  # one row per member
    random_return = sum(float(r["train_return"]) for r in train if r["phase"] == "warmup") / 2
    final = [r for r in _rows(tmp_path / "learn" / "eval.csv") if r["step"] == "4000"]
    assert {r["variant"] for r in final} == {"sac", "sac_ct"}
    for row in final:
        assert float(row["return_mean"]) > max(2.5 * random_return, random_return + 50), (
            row, random_return)
