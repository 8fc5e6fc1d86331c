"""The study runner's side of concurrent programs: the process pool, the order, a killed
worker, the resume, MPS's faults and its absence. The runs are stand-in processes (a small
Python script per run) so that no program compiles; the runner cannot tell them apart."""

import json
import os
import signal
import sys
import threading
import time
from pathlib import Path

import pytest

from ctjax.config import parse
from ctjax.study import mps, runner
from ctjax.study import plan as study

# A stand-in run: sleeps, then finishes (summary.json), dies (a checkpoint, then SIGKILL), or
# prints what a client of a faulted MPS server prints and fails. ``once`` fails only the first
# time, as a run that an MPS restart lets through.
FAKE = """
import json, os, signal, sys, time
from pathlib import Path
run_dir, behaviour, seconds = Path(sys.argv[1]), sys.argv[2], float(sys.argv[3])
run_dir.mkdir(parents=True, exist_ok=True)
marker = run_dir.parent / (run_dir.name + ".tried")
first = not marker.exists()
marker.write_text("x")
time.sleep(seconds)
if behaviour == "die":
    (run_dir / "checkpoints" / "1000").mkdir(parents=True, exist_ok=True)
    os.kill(os.getpid(), signal.SIGKILL)
if behaviour == "mps" and first:
    print("CUDA error: CUDA_ERROR_MPS_SERVER_NOT_READY", flush=True)
    sys.exit(1)
(run_dir / "summary.json").write_text(json.dumps({"finished": True}))
"""


class FakeDaemon:
    def __init__(self, fails=False):
        self.fails, self.calls = fails, []

    def environ(self):
        return {"CUDA_MPS_PIPE_DIRECTORY": "/nowhere"}

    def start(self):
        self.calls.append("start")
        if self.fails:
            raise mps.MPSError("nvidia-cuda-mps-control is not on PATH")

    def stop(self):
        self.calls.append("stop")

    def restart(self):
        self.calls.append("restart")


def _plan(*names):
    argv = ("env=hopper", "steps=1000", "train.warmup=300", "seeds=2")
    return [study.StudyRun(name, "hopper", "sac", argv) for name in names]


def _fake_command(behaviours, seconds=0.3, seen=None):
    def make(out, run, state, time_limit):
        if seen is not None:
            seen.append((run.name, state))
        return [sys.executable, "-c", FAKE, str(out / run.name), behaviours.get(run.name, "ok"),
                str(seconds)]
    return make


def _schedule(out: Path) -> list[dict]:
    return json.loads((out / "schedule.json").read_text())


def test_two_workers_run_two_programs_at_once_and_record_the_schedule(tmp_path):
    workers = [runner.Worker(None, 0.4), runner.Worker(None, 0.4)]
    code = runner.run_study(tmp_path, _plan("a", "b", "c", "d"), workers, poll_s=0.05,
                            make_command=_fake_command({}, seconds=1.0))
    assert code == 0
    call, = _schedule(tmp_path)
    runs = sorted(call["runs"], key=lambda r: r["start"])
    assert [r["outcome"] for r in runs] == ["done"] * 4
    assert runs[0]["start"] < runs[1]["end"] and runs[1]["start"] < runs[0]["end"]
    assert call["makespan_s"] < 3.5  # two at a time: about 2 s, not 4


def test_a_killed_run_is_marked_the_others_finish_and_the_next_call_resumes_it(tmp_path,
                                                                                capsys):
    planned = _plan("a", "b", "c")
    code = runner.run_study(tmp_path, planned, [runner.Worker(None, None)], poll_s=0.05,
                            make_command=_fake_command({"b": "die"}))
    assert code == 1 and "run b failed" in capsys.readouterr().err
    assert [study.status(tmp_path / n) for n in "abc"] == ["done", "stopped", "done"]
    seen = []
    assert runner.run_study(tmp_path, planned, [runner.Worker(None, None)], poll_s=0.05,
                            make_command=_fake_command({}, seen=seen)) == 0
    assert seen == [("b", "stopped")]  # resumed from its checkpoint; the others not rerun


def test_an_mps_fault_restarts_the_daemon_and_runs_the_run_again(tmp_path):
    daemon = FakeDaemon()
    code = runner.run_study(tmp_path, _plan("a", "b"), [runner.Worker(None, 0.4)] * 2,
                            poll_s=0.05, daemon=daemon,
                            make_command=_fake_command({"a": "mps"}))
    assert code == 0 and daemon.calls == ["start", "restart", "stop"]
    outcomes = [r["outcome"] for r in _schedule(tmp_path)[0]["runs"] if r["run"] == "a"]
    assert outcomes == ["mps fault: run again", "done"]


def test_without_mps_it_says_so_and_runs_one_program_per_card(tmp_path, capsys):
    daemon = FakeDaemon(fails=True)
    code = runner.run_study(tmp_path, _plan("a", "b"), [runner.Worker("0", 0.4)] * 4,
                            poll_s=0.05, daemon=daemon, make_command=_fake_command({}))
    err = capsys.readouterr().err
    assert code == 0 and "CUDA MPS could not start" in err and err.count("MPS") == 1
    assert _schedule(tmp_path)[0]["workers"] == [{"gpu": "0", "memory_fraction": None}]


@pytest.fixture
def ctrl_c_raises():
    """SIGINT raises KeyboardInterrupt, as a shell's Ctrl-C does in a foreground process: a
    test process started in the background (or an xdist worker) may inherit SIGINT ignored."""
    previous = signal.signal(signal.SIGINT, signal.default_int_handler)
    yield
    signal.signal(signal.SIGINT, previous)


def test_ctrl_c_stops_the_running_run_starts_no_other_and_stops_the_daemon(tmp_path,
                                                                           ctrl_c_raises):
    daemon = FakeDaemon()
    interrupt = threading.Timer(1.0, lambda: os.kill(os.getpid(), signal.SIGINT))
    interrupt.start()
    began = time.monotonic()
    with pytest.raises(KeyboardInterrupt):
        runner.run_study(tmp_path, _plan("a", "b"), [runner.Worker(None, 0.4)], poll_s=0.05,
                         daemon=daemon, make_command=_fake_command({}, seconds=30.0))
    assert time.monotonic() - began < 10  # "a" was terminated, not waited for
    assert daemon.calls == ["start", "stop"]
    call, = _schedule(tmp_path)
    assert [(r["run"], r["exit"]) for r in call["runs"]] == [("a", -signal.SIGTERM)]
    assert not (tmp_path / "b").exists()


def test_the_longest_program_starts_first():
    planned = study.runs(("hopper", "gym/ant", "cheetah"), ("sac", "td3"), seeds=10)
    programs = [parse([*run.argv, "out=unused"]).program for run in planned]
    ordered = [run.name for run in runner.longest_first(planned, programs, "gpu")]
    assert ordered[:2] == ["gym-ant-sac", "gym-ant-td3"]  # 9.4 ms a step against 2.4-2.9
    assert ordered.index("hopper-sac") < ordered.index("hopper-td3")  # 90 members against 20


def test_the_authors_schedule_counts_its_longer_loop():
    planned = [*study.runs(("hopper",), ("td3",), seeds=10),
               *study.runs(("hopper",), ("sac",), seeds=10, protocol="authors-")]
    programs = [parse([*run.argv, "out=unused"]).program for run in planned]
    assert [p.members for p in programs] == [20, 20]
    ordered = [run.name for run in runner.longest_first(planned, programs, "gpu")]
    assert ordered == ["authors-hopper-sac", "hopper-td3"]  # an update or a step per iteration


def test_the_default_worker_count_follows_the_card_and_the_programs():
    programs = [parse([*run.argv, "out=unused"]).program
                for run in study.runs(study.ENVS, study.LEARNERS, seeds=10)]
    gib = 1 << 30
    assert runner.default_workers(programs, 1, 80 * gib) == 8  # 8 programs, room for more
    assert runner.default_workers(programs, 2, 80 * gib) == 4  # one program per worker
    assert runner.default_workers(programs, 1, 12 * gib) == 1  # the ant SAC program's buffers
    assert runner.default_workers(programs, 0, None) == 1


def test_workers_share_a_card_s_memory_and_name_their_gpu():
    one = runner.workers_for(["0"], 4)
    assert [w.environ() for w in one] == [{"XLA_PYTHON_CLIENT_MEM_FRACTION": "0.200"}] * 4
    two = runner.workers_for(["0", "1"], 1)
    assert [w.environ() for w in two] == [{"CUDA_VISIBLE_DEVICES": "0"},
                                         {"CUDA_VISIBLE_DEVICES": "1"}]
    assert runner.workers_for([], 4) == [runner.Worker(None, None)]


@pytest.mark.parametrize("log, fault", [
    ("RuntimeError: CUDA_ERROR_MPS_CLIENT_TERMINATED", True),
    ("ValueError: nan in the critic", False)])
def test_an_mps_fault_is_read_from_the_log(log, fault):
    assert mps.client_fault(log) == fault


def test_the_study_bar_counts_learning_only_not_the_warm_up(tmp_path):
    program = parse(["algo=td3", "seeds=2", "steps=20000", "train.warmup=5000",
                     "out=x"]).program  # 2 members
    run_dir = tmp_path / "hopper-td3"
    assert runner.learned(run_dir, program) == 0
    run_dir.mkdir()
    (run_dir / "train.csv").write_text("step,member\n5000,0\n")  # the warm-up's row
    assert runner.learned(run_dir, program) == 0
    (run_dir / "train.csv").write_text("step,member\n5000,0\n10000,0\n")
    assert runner.learned(run_dir, program) == 2 * 5000
    (run_dir / "summary.json").write_text('{"finished": true}')
    assert runner.learned(run_dir, program) == runner.learning_size(program) == 2 * 15000
