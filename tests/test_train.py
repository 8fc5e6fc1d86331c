"""Whole-program behaviour: member independence (MJX hopper, and the toy env for another
member count) and learning on hopper."""

import csv
import functools
import os
import subprocess
import sys

import jax
import numpy as np
import pytest

from ctjax import config, programs, run
from ctjax.members import expand, member_params
from ctjax.train import compile_members, merged_warmup
from tests.conftest import OLDER_FUSION_EMITTERS, toy_trainer


def _rows(path):
    with open(path, newline="") as file:
        return list(csv.DictReader(file))


def _by_seed(rows, seed):
    keep = ("step", "seed", "variant", "return_mean", "return_std")
    return [{k: r[k] for k in keep} for r in rows if r["seed"] == str(seed)]


@pytest.mark.xdist_group("hopper_run")
def test_a_member_depends_only_on_its_seed(hopper_run, tiny_args, tmp_path):
    assert run.main(tiny_args("env=hopper", "algo=sac_ct", "seeds=2", "seed=1", out="b")) == 0
    first = _by_seed(_rows(hopper_run[0] / "eval.csv"), 1)  # member 1 of seeds 0, 1
    second = _by_seed(_rows(tmp_path / "b" / "eval.csv"), 1)  # member 0 of seeds 1, 2
    assert first == second and len(first) == 2


def test_another_member_count_agrees_at_the_first_evaluation(tiny_args, tmp_path, monkeypatch):
    # The toy env: the question is the members' vmap, not the physics, and a one-member hopper
    # run would compile every MJX program afresh (about 110 s of the suite).
    monkeypatch.setattr(run, "make_trainer", toy_trainer)
    monkeypatch.setattr(run, "_programs", functools.lru_cache(maxsize=4)(run._programs.__wrapped__))
    for name, seeds, seed in [("pair", "seeds=2", "seed=0"), ("solo", "seeds=1", "seed=1")]:
        assert run.main(tiny_args("algo=sac_ct", seeds, seed, "steps=80", out=name)) == 0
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
    # CLI at the default optimisation level, with only conftest's older fusion emitters (on 2
    # cores, 138 s against 162 s with the newer ones, at the same 250 member-steps/s)
    env = {**os.environ, "XLA_FLAGS": OLDER_FUSION_EMITTERS}
    subprocess.run([sys.executable, "-m", "ctjax.train", *argv], env=env, check=True,
                   capture_output=True, timeout=600)
    train = _rows(tmp_path / "learn" / "train.csv")
    assert sum(r["phase"] == "warmup" for r in train) == 2  # 20 pieces, one row per member
    random_return = sum(float(r["train_return"]) for r in train if r["phase"] == "warmup") / 2
    final = [r for r in _rows(tmp_path / "learn" / "eval.csv") if r["step"] == "4000"]
    assert {r["variant"] for r in final} == {"sac", "sac_ct"}
    for row in final:
        assert float(row["return_mean"]) > max(2.5 * random_return, random_return + 50), (
            row, random_return)


def test_a_warmup_in_pieces_ends_where_one_execution_ends_whether_waited_for_or_not():
    cfg = config.parse(["algo=sac_ct", "seeds=2", "steps=150", "train.warmup=100",
                        "train.batch_size=8", "train.hidden_size=8", "eval.every=50",
                        "eval.episodes=1", "out=unused"])
    trainer = toy_trainer(cfg)
    params = member_params(expand(cfg))
    init = jax.jit(jax.vmap(trainer.init))
    whole_state, whole = compile_members(trainer.warmup, 100)(init(params), params)
    count, length = programs.warmup_pieces(100)
    piece = compile_members(trainer.warmup, length)
    state, summaries = programs.warmed_up(piece, init(params), params, 100)
    asked = []  # the autotuning question, asked after each piece: yes, then no
    waited_state, _ = programs.warmed_up(piece, init(params), params, 100,
                                         lambda: asked.append(len(asked)) or len(asked) == 1)
    pieces = jax.device_get(summaries)
    assert (count, len(pieces)) == (2, 2) and all((p["episodes"] > 0).all() for p in pieces)
    assert asked == [0, 1]
    for ended in (state, waited_state):
        jax.tree.map(lambda a, b: np.testing.assert_allclose(a, b, rtol=1e-6),
                     jax.device_get(ended), jax.device_get(whole_state))
    merged, whole = merged_warmup(pieces), jax.device_get(whole)
    assert set(merged) == set(whole)
    for key, value in whole.items():
        np.testing.assert_allclose(merged[key], value, rtol=1e-6, err_msg=key)


def test_merged_warmup_weights_returns_by_episodes_and_skips_pieces_without_episodes():
    piece = lambda episodes, train_return, step: {
        "episodes": np.array(episodes), "train_return": np.array(train_return, np.float32),
        "nonfinite": np.array([0, step]), "diverged": np.array([False, False]),
        "step": np.array([step, step])}
    merged = merged_warmup([piece([2, 0], [10.0, np.nan], 50), piece([1, 0], [40.0, np.nan], 100),
                            piece([0, 0], [np.nan, np.nan], 150)])
    np.testing.assert_allclose(merged["train_return"], [20.0, np.nan])  # (2*10 + 40) / 3
    assert list(merged["episodes"]) == [3, 0] and list(merged["step"]) == [150, 150]
    assert list(merged["nonfinite"]) == [0, 150]
