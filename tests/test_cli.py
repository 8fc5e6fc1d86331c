"""The command line: a tiny end-to-end run per env, and one clear line for each bad input."""

import csv
import json
import subprocess
import sys

import numpy as np
import pytest

from ctjax import config, overrides, settings
from ctjax.logs import EVAL_COLUMNS, TRAIN_COLUMNS
from ctjax.console import eval_returns
from ctjax.train import main


def _rows(path):
    with open(path, newline="") as file:
        return list(csv.DictReader(file))


# Both learners, with and without c.t., on three of Brax's envs. Cheetah is left out to keep
# the suite within CI's 10 minutes: its step is checked against Brax's (test_envs), and the
# gym/cheetah sweep (test_gym_tasks) runs everything past the env end to end.
@pytest.mark.parametrize("env, algo", [
    pytest.param("hopper", "sac_ct", marks=pytest.mark.xdist_group("hopper_run")),
    ("walker2d", "td3_ct"), ("ant", "sac")])
def test_tiny_run_writes_config_logs_and_summary(env, algo, tiny_args, tmp_path, capsys,
                                                 request):
    if env == "hopper":  # the shared run of conftest.hopper_run
        out, _ = request.getfixturevalue("hopper_run")
    else:
        assert main(tiny_args(f"env={env}", f"algo={algo}", "seeds=2")) == 0
        out = tmp_path / "run"
        printed = capsys.readouterr().out
        assert printed.startswith(f"ctjax: {settings.ENV_ALIASES[env]}, 2 members (1 variant x "
                                  "2 seeds), 120 steps each\n")
        assert f"algo={algo} seeds=2 steps=120 " in printed and "physics.iterations" not in printed
        assert f"ctjax: writing to {out.absolute()} (" in printed
        compiling = printed.index(
            "ctjax: compiling learn (40 steps), init, warmup (40 steps), evaluate")
        assert compiling < printed.index("ctjax: compiled in ") < printed.index("member-steps/s")
    assert sorted(p.name for p in out.iterdir()) == [
        "checkpoints", "config.json", "eval.csv", "members.csv",
        "summary.json", "train.csv"]
    resolved = json.loads((out / "config.json").read_text())
    assert resolved["env"] in ("hopper", "walker", "ant", "cheetah") and resolved["algo"] == algo
    assert resolved["physics.iterations"] >= 1 and resolved["physics.ls_iterations"] >= 1

    evals = _rows(out / "eval.csv")
    assert list(evals[0]) == EVAL_COLUMNS
    assert [(r["step"], r["member"], r["seed"]) for r in evals] == [
        (str(step), str(m), str(m)) for step in (80, 120) for m in (0, 1)]
    assert all(r["variant"] == algo for r in evals)
    assert all(np.isfinite(float(r["return_mean"])) for r in evals)

    train = _rows(out / "train.csv")
    assert list(train[0]) == TRAIN_COLUMNS
    assert [r["phase"] for r in train] == ["warmup"] * 2 + ["learn"] * 4
    learn = train[2:]
    assert all(np.isfinite(float(r["critic_loss"])) for r in learn)
    with_ct = algo.endswith("_ct")  # a program without c.t. members has no discriminator
    assert all((r["beta"] != "" and r["distance"] != "") == with_ct for r in learn)
    assert all(r["nonfinite"] == "0" and r["diverged"] == "False" for r in train)
    assert all((r["alpha"] != "") == algo.startswith("sac") for r in learn)

    summary = json.loads((out / "summary.json").read_text())
    assert summary["members"] == 2 and len(summary["final"]) == 2
    assert summary["final"][1]["return_mean"] == float(evals[-1]["return_mean"])
    timing = summary["timing"]  # the run waits for part of the compile, or all of it
    assert 0 <= timing["compile_wait_s"] <= timing["compile_s"] + 0.1
    assert timing["run_s"] > 0 and np.isfinite(timing["member_steps_per_s"])
    assert summary["finished"] and summary["step"] == 120 and summary["stopped"] is None
    assert summary["diverged_members"] == [] and not any(r["diverged"] for r in summary["final"])


BAD = [
    (["env=pong"], "env='pong'", "allowed: hopper"),
    (["algo=ppo"], "algo='ppo'", "allowed: sac"),
    (["ct.tolerence=0.1"], "unknown key 'ct.tolerence'", "did you mean ct.tolerance?"),
    (["lr=1e-3"], "unknown key 'lr'", "did you mean sac.lr, td3.lr?"),
    (["steps=many"], "steps='many'", "integer"),
    (["ct.tune_beta=maybe"], "ct.tune_beta='maybe'", "true or false"),
    (["steps=0"], "steps=0", "positive"),
    (["seeds=-2"], "seeds=-2", "positive"),
    (["train.batch_size=0"], "train.batch_size=0", "positive"),
    (["train.batch_size=512", "train.warmup=300"], "train.batch_size=512",
     "train.batch_size <= 300"),
    (["ct.tolerance=0"], "ct.tolerance=0.0", "> 0"),
    (["sweep.ct.tolerance=[0.1,-0.05]"], "ct.tolerance=-0.05", "> 0"),
    (["ct.beta=1.5"], "ct.beta=1.5", "(0, 1]"),
    (["ct.beta=0"], "ct.beta=0.0", "(0, 1]"),
    (["sweep.algo=[sac,td3_ct]"], "sweep.algo", "one learner"),
    (["sweep.seeds=[1,2]"], "sweep.seeds", "allowed: sweep.algo"),
]


@pytest.mark.parametrize("argv, names, allowed", BAD, ids=[" ".join(a) for a, _, _ in BAD])
def test_bad_input_gets_one_line_and_writes_nothing(argv, names, allowed, tmp_path, capsys):
    out = tmp_path / "never"
    assert main([*argv, f"out={out}"]) == 2
    captured = capsys.readouterr()
    lines = captured.err.strip().splitlines()
    assert len(lines) == 1 and names in lines[0] and allowed in lines[0], lines
    assert captured.out == "" and not out.exists()


def test_out_dir_that_is_not_empty_is_refused(tmp_path, capsys):
    (tmp_path / "taken").mkdir()
    (tmp_path / "taken" / "notes.txt").write_text("mine")
    assert main([f"out={tmp_path / 'taken'}"]) == 2
    err = capsys.readouterr().err
    assert "already exists and is not empty" in err and "taken" in err
    assert sorted(p.name for p in (tmp_path / "taken").iterdir()) == ["notes.txt"]


def test_module_entry_point_prints_one_error_line_and_nothing_else(tmp_path):
    result = subprocess.run([sys.executable, "-m", "ctjax.train", "env=pong",
                             f"out={tmp_path / 'x'}"], capture_output=True, text=True,
                            timeout=120)
    assert result.returncode == 2
    assert result.stdout == ""  # MJX's import notices and Brax's warning are silenced
    assert result.stderr.splitlines() == [
        "ctjax: error: env='pong' is not allowed; allowed: " + ", ".join(settings.CHOICES["env"])]
    assert not (tmp_path / "x").exists()


def test_help_lists_every_key_with_its_default_and_starts_nothing(tmp_path):
    result = subprocess.run([sys.executable, "-m", "ctjax.train", "--help"], cwd=tmp_path,
                            capture_output=True, text=True, timeout=120)
    assert result.returncode == 0 and result.stderr == ""
    rows = {line.split()[0]: line.split()[1] for line in result.stdout.splitlines()
            if line and line.split()[0] in overrides.LEAVES}
    assert set(rows) == set(overrides.LEAVES)
    assert rows["steps"] == "200000" and rows["ct.tolerance"] == "0.1" and rows["out"] == "none"
    assert "one of sac, sac_ct, td3, td3_ct" in result.stdout and "1e5" in result.stdout
    assert list(tmp_path.iterdir()) == []


def test_a_key_given_twice_is_a_one_line_error_that_writes_nothing(tmp_path, capsys,
                                                                   monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert main(["env=hopper", "env=walker", "steps=100"]) == 2
    err = capsys.readouterr().err
    assert "env is given more than once (env=hopper, env=walker)" in err
    assert err.count("\n") == 1 and not any(tmp_path.iterdir())


def test_a_sweep_s_default_run_directory_names_its_variant_count():
    assert config.parse(["sweep.algo=[sac,sac_ct]"]).run.out.startswith("runs/hopper-2-variants-")
    assert config.parse(["algo=td3"]).run.out.startswith("runs/hopper-td3-")


def test_the_bar_shows_each_variants_evaluation_return_apart():
    rows = [{"variant": "sac", "return_mean": 10.0}, {"variant": "sac", "return_mean": 21.0},
            {"variant": "sac_ct", "return_mean": 5.0}]
    assert eval_returns(rows) == "eval return sac=16 sac_ct=5"
