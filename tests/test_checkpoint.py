"""Checkpoints: exact resume, determinism, extension, crashes, and bad checkpoints."""

import json
import os
import shutil
import signal
import subprocess
import sys
import time

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from ctjax import checkpoint, config, devices, programs
from ctjax.members import expand, member_params
from ctjax.train import main
from ctjax.trainer import compile_members, diverged, make_trainer
from tests.conftest import override, toy_trainer

pytestmark = pytest.mark.xdist_group("hopper_run")  # one worker builds the shared run once


def _logs(run_dir):
    return [(run_dir / name).read_text() for name in ("eval.csv", "train.csv")]


def _restored(run_dir, argv):
    cfg = config.parse(argv)
    trainer = make_trainer(cfg.program)
    members = expand(cfg.program, cfg.run.seed)
    _, like = programs.placed(trainer, members, devices.member_sharding(len(members)))
    identity = checkpoint.identity(cfg.program, len(members), like)
    state, meta = checkpoint.restore(run_dir, like, identity)
    return state, meta


def test_same_command_twice_gives_identical_logs(hopper_run, tmp_path):
    out, argv = hopper_run
    again = tmp_path / "again"
    assert main(override(argv, f"out={again}")) == 0
    assert _logs(again) == _logs(out)


def test_run_stopped_at_each_checkpoint_and_resumed_is_bit_identical(hopper_run, tmp_path, capsys):
    out, argv = hopper_run
    split = tmp_path / "split"
    assert main(override(argv, f"out={split}", "stop_after=40")) == 0  # after the warm-up
    assert "resume=" in capsys.readouterr().out
    stopped = json.loads((split / "summary.json").read_text())
    assert (stopped["finished"], stopped["step"], stopped["stopped"]) == (False, 40,
                                                                          "stop_after=40")
    assert main([f"resume={split}", "stop_after=80"]) == 0
    assert main([f"resume={split}"]) == 0
    assert _logs(split) == _logs(out)
    finished = json.loads((split / "summary.json").read_text())
    assert finished["finished"] and finished["timing"]["resumed_at"] == 80

    whole, _ = _restored(out, argv)
    resumed, meta = _restored(split, override(argv, f"out={split}"))
    assert meta["step"] == 120
    jax.tree.map(lambda a, b: np.testing.assert_array_equal(np.asarray(a), np.asarray(b)),
                 whole, resumed)
    assert sorted(p.name for p in (split / "checkpoints").iterdir()) == ["120", "80"]  # keep=2


def test_resume_with_more_steps_continues_the_logs(hopper_run, tmp_path):
    out, _ = hopper_run
    longer = tmp_path / "longer"
    shutil.copytree(out, longer)
    assert main([f"resume={longer}", "steps=160"]) == 0
    steps = [line.split(",")[0] for line in (longer / "eval.csv").read_text().splitlines()[1:]]
    assert steps == ["80", "80", "120", "120", "160", "160"]
    assert json.loads((longer / "config.json").read_text())["steps"] == 160
    assert json.loads((longer / "summary.json").read_text())["final"][0]["step"] == 160


def _spawn(argv, output=subprocess.DEVNULL):
    env = {**os.environ, "JAX_COMPILATION_CACHE_DIR": jax.config.jax_compilation_cache_dir,
           "JAX_PERSISTENT_CACHE_MIN_COMPILE_TIME_SECS": "1"}
    return subprocess.Popen([sys.executable, "-m", "ctjax.train", *argv], env=env,
                            stdout=output, stderr=output, text=True)


def _lines(path):
    return len(path.read_text().splitlines()) if path.is_file() else 0


def test_ctrl_c_checkpoints_at_the_segment_end_and_the_run_resumes_bit_identically(
        hopper_run, tmp_path):
    out, argv = hopper_run
    stopped = tmp_path / "interrupted"
    process = _spawn(override(argv, "checkpoint.every=1000", f"out={stopped}"), subprocess.PIPE)
    deadline = time.time() + 300
    while _lines(stopped / "train.csv") < 3 and time.time() < deadline:  # the warm-up's rows
        time.sleep(0.002)
    process.send_signal(signal.SIGINT)
    output, errors = process.communicate(timeout=300)
    assert process.returncode == 130, errors
    assert "Traceback" not in errors and f"resume={stopped}" in output
    summary = json.loads((stopped / "summary.json").read_text())
    assert (summary["finished"], summary["stopped"]) == (False, "SIGINT")
    # the end of the segment the signal came in: the warm-up's, if it came before the first
    # learning chunk began (a slow machine), else that chunk's
    assert summary["step"] in (40, 80)
    assert checkpoint.latest(stopped) == summary["step"]
    assert main([f"resume={stopped}"]) == 0
    assert _logs(stopped) == _logs(out)


def _kill_when(process, ready, timeout=300):
    deadline = time.time() + timeout
    while not ready() and time.time() < deadline and process.poll() is None:
        time.sleep(0.002)
    seen = ready()
    process.send_signal(signal.SIGKILL)
    process.wait()
    return seen


def _entries(run_dir):
    directory = run_dir / "checkpoints"
    return os.listdir(directory) if directory.is_dir() else []


def test_kill_9_during_a_checkpoint_write_loses_only_the_steps_since_the_one_before(
        hopper_run, tmp_path):
    # One SIGKILL for both crashes: a kill while only training runs leaves these files less the
    # half-written directory, and a second killed process would add about 90 s to the suite.
    out, argv = hopper_run
    killed = tmp_path / "mid_write"
    process = _spawn(override(argv, f"out={killed}"))

    def writing_a_later_one():
        names = _entries(killed)
        return any(n.isdigit() for n in names) and any("tmp" in n for n in names)

    assert _kill_when(process, writing_a_later_one)
    assert any("tmp" in n for n in _entries(killed))  # the write was cut short
    step = checkpoint.latest(killed)
    assert step is not None and step < 120
    assert main([f"resume={killed}"]) == 0
    assert _logs(killed) == _logs(out)


def test_a_half_written_checkpoint_is_ignored(hopper_run, tmp_path):
    out, argv = hopper_run
    crashed = tmp_path / "crashed"
    shutil.copytree(out, crashed)
    # What a crash mid-write leaves: orbax's temporary directory, never renamed.
    newest = crashed / "checkpoints" / "120"
    newest.rename(crashed / "checkpoints" / "120.orbax-checkpoint-tmp-1")
    for data in (crashed / "checkpoints" / "120.orbax-checkpoint-tmp-1").rglob("*"):
        if data.is_file():
            data.write_bytes(data.read_bytes()[: len(data.read_bytes()) // 2])
    assert checkpoint.latest(crashed) == 80
    assert main([f"resume={crashed}"]) == 0
    assert _logs(crashed) == _logs(out)


@pytest.mark.parametrize("edit, named", [({"seeds": 3}, "members=2, run has 3"),
                                         ({"env": "walker"}, "env='hopper', run has 'walker'")])
def test_incompatible_checkpoint_is_named_in_one_line(hopper_run, tmp_path, capsys, edit, named):
    out, _ = hopper_run
    other = tmp_path / "other"
    shutil.copytree(out, other)
    saved = json.loads((other / "config.json").read_text())
    (other / "config.json").write_text(json.dumps({**saved, **edit}))
    assert main([f"resume={other}"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "does not match this run" in err[0] and named in err[0], err


def test_a_checkpoint_of_another_state_layout_is_named_in_one_line(hopper_run, tmp_path, capsys):
    out, _ = hopper_run
    older = tmp_path / "older"
    shutil.copytree(out, older)
    meta_files = [path for path in (older / "checkpoints" / "120" / "meta").rglob("*")
                  if path.is_file() and "state_arrays" in path.read_text()]
    assert len(meta_files) == 1
    meta = json.loads(meta_files[0].read_text())
    arrays = meta["identity"]["state_arrays"]
    meta["identity"]["state_arrays"] = arrays + 106  # as if the env state held all of mjx.Data
    meta_files[0].write_text(json.dumps(meta))
    assert main([f"resume={older}"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and f"state_arrays={arrays + 106}, run has {arrays}" in err[0], err


def test_truncated_checkpoint_is_reported_in_one_line(hopper_run, tmp_path, capsys):
    out, _ = hopper_run
    broken = tmp_path / "broken"
    shutil.copytree(out, broken)
    for data in (broken / "checkpoints" / "120" / "state").rglob("*"):
        if data.is_file() and data.stat().st_size > 1000:
            data.write_bytes(data.read_bytes()[:100])
    assert main([f"resume={broken}"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "checkpoint 120" in err[0] and "unreadable" in err[0], err


def test_resume_refuses_changes_other_than_steps(hopper_run, capsys):
    out, _ = hopper_run
    assert main([f"resume={out}", "ct.tolerance=0.2"]) == 2
    assert "ct.tolerance cannot change on resume" in capsys.readouterr().err


def test_a_diverged_member_is_flagged_and_leaves_the_others_alone():
    cfg = config.parse(["algo=sac_ct", "seeds=2", "steps=24", "train.warmup=12",
                        "eval.every=12", "train.batch_size=8", "train.hidden_size=8",
                        "eval.episodes=1", "out=unused"])
    trainer = toy_trainer(cfg.program)
    params = member_params(expand(cfg.program, cfg.run.seed))
    warmup, learn = compile_members(trainer.warmup, 12), compile_members(trainer.learn, 12)

    def train(poison: bool):
        state = jax.jit(jax.vmap(trainer.init))(params)
        state, _ = warmup(state, params)
        if poison:
            actor = jax.tree.map(lambda x: x.at[0].set(jnp.nan), state.agent.actor)
            state = state.replace(agent=state.agent.replace(actor=actor))
        return learn(state, params)

    clean_state, clean = train(poison=False)
    poisoned_state, poisoned = train(poison=True)
    assert list(np.asarray(poisoned["diverged"])) == [True, False]
    assert list(np.asarray(clean["diverged"])) == [False, False]
    assert list(np.asarray(jax.vmap(diverged)(poisoned_state))) == [True, False]
    member_1 = lambda tree: jax.tree.map(lambda x: np.asarray(x)[1], tree)
    jax.tree.map(np.testing.assert_array_equal, member_1(poisoned_state.agent),
                 member_1(clean_state.agent))
