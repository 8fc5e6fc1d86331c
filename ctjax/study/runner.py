"""The study's runs as processes: each run of :mod:`ctjax.study.plan` is its own
``python -m ctjax.train`` process; finished runs are skipped and stopped ones resume from their
newest checkpoint.

Workers: ``workers`` processes per GPU (one worker on whatever JAX finds where there is no
GPU). With more than one per card the runner starts a CUDA MPS daemon (:mod:`ctjax.study.mps`)
for the study, gives each process an equal share of the card's memory with room left for
MuJoCo Warp's own allocations, and stops the daemon at the end, on Ctrl-C and on errors. Where
MPS cannot start it says so and runs one program per card at a time: time-slicing several is
never the fallback. The runs start longest first (:func:`ctjax.study.plan.estimated_s`).

Faults: a run whose process fails is reported and left to resume from its last checkpoint on
the next call, while the others go on. A run ended by its MPS server's fault (which ends every
client of the server) is run again once the daemon has restarted.

Each process's output goes to ``out/logs/<run>.log``; one progress bar counts the study's
member-steps, and ``out/schedule.json`` records each run's start, end, worker and outcome and
the call's makespan.
"""

from __future__ import annotations

import datetime
import json
import math
import os
import shutil
import subprocess
import sys
import threading
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Callable

from tqdm import tqdm

from ctjax.config import parse
from ctjax.console import BAR_FORMAT, learning_pace
from ctjax.settings import ProgramConfig
from ctjax.study import mps
from ctjax.study import plan as study

MAX_WORKERS = 8  # per card; 8 processes under MPS ran 3.5x one alone on an H100
CARD_SHARE = 0.8  # of a card's memory for the XLA pools of its processes; the rest: Warp, MPS
MPS_RESTARTS = 3  # per call, before a faulting run counts as failed


def gpu_ids(requested: int | None, environ=os.environ) -> list[str]:
    """The ids of the GPUs the study may use (``CUDA_VISIBLE_DEVICES``, else every GPU that
    ``nvidia-smi`` lists), the first ``requested`` of them; none without a GPU."""
    visible = environ.get("CUDA_VISIBLE_DEVICES")
    if visible is not None:
        ids = [i.strip() for i in visible.split(",") if i.strip()]
    elif shutil.which("nvidia-smi"):
        listing = subprocess.run(["nvidia-smi", "-L"], capture_output=True, text=True)
        ids = [str(i) for i, line in enumerate(listing.stdout.splitlines())
               if line.startswith("GPU")]
    else:
        ids = []
    return ids[:requested] if requested else ids


def _first_gpu(query: str) -> str | None:
    if not shutil.which("nvidia-smi"):
        return None
    listing = subprocess.run(["nvidia-smi", f"--query-gpu={query}",
                              "--format=csv,noheader,nounits"], capture_output=True, text=True)
    lines = listing.stdout.strip().splitlines()
    return lines[0].strip() if lines else None


def card_bytes() -> int | None:
    """The first GPU's memory, from ``nvidia-smi``; None without one."""
    total = _first_gpu("memory.total")
    return int(total) << 20 if total and total.isdigit() else None


@dataclass(frozen=True)
class Worker:
    """One process slot: its GPU (None: whatever JAX finds) and its share of the card's
    memory for XLA (None: JAX's default)."""
    gpu: str | None
    memory_fraction: float | None

    def environ(self) -> dict[str, str]:
        env = {}
        if self.gpu is not None:
            env["CUDA_VISIBLE_DEVICES"] = self.gpu
        if self.memory_fraction is not None:
            env["XLA_PYTHON_CLIENT_MEM_FRACTION"] = f"{self.memory_fraction:.3f}"
        return env

    @property
    def name(self) -> str:
        return "cpu-or-default" if self.gpu is None else f"gpu{self.gpu}"


def default_workers(programs: list[ProgramConfig], gpus: int, card: int | None) -> int:
    """Processes per card: as many as the programs' replay buffers leave room for in
    ``CARD_SHARE`` of a card of ``card`` bytes, at most one per program per card and
    :data:`MAX_WORKERS`; 1 without a GPU."""
    if not gpus or card is None or not programs:
        return 1
    largest = max(study.program_bytes(p.env, p.members,
                                      min(p.steps, p.train.buffer_size)) for p in programs)
    fit = int(CARD_SHARE * card // largest)
    return max(1, min(fit, MAX_WORKERS, math.ceil(len(programs) / gpus)))


def workers_for(gpus: list[str], per_card: int) -> list[Worker]:
    """``per_card`` workers for each GPU (one on whatever JAX finds where there is none)."""
    if not gpus:
        return [Worker(None, None)]
    share = CARD_SHARE / per_card if per_card > 1 else None
    single = len(gpus) == 1
    return [Worker(None if single else gpu, share) for gpu in gpus for _ in range(per_card)]


def command(out: Path, run: study.StudyRun, state: str, time_limit: float | None) -> list[str]:
    """The training command of ``run``: a new run, or ``resume=`` of a stopped one."""
    run_dir = out / run.name
    args = [f"resume={run_dir}"] if state == "stopped" else [*run.argv, f"out={run_dir}"]
    if time_limit is not None:
        args.append(f"time_limit={max(time_limit, 1):.0f}")
    return [sys.executable, "-m", "ctjax.train", *args]


def longest_first(planned: list[study.StudyRun], programs: list[ProgramConfig],
                  backend: str) -> list[study.StudyRun]:
    """``planned`` (whose parsed programs are ``programs``) by expected learning time, longest
    first, each under the physics its ``physics.impl`` takes on ``backend`` (gpu or cpu)."""
    from ctjax.tasks import physics

    def cost(pair: tuple[study.StudyRun, ProgramConfig]) -> float:
        run, program = pair
        try:
            impl = physics.resolve(program.physics.impl, run.env, backend,
                                   members=program.members)
        except physics.PhysicsError:  # the run itself will say so
            impl = "jax"
        return study.estimated_s(run.env, impl, program.members, program.steps,
                                 program.train.updates)
    return [run for run, _ in sorted(zip(planned, programs), key=cost, reverse=True)]


def _now() -> str:
    return datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds")


class _Pool:
    """What the workers of one call share: the runs left (``queue``, in order), those running,
    each finished run's schedule entry, and the runs that failed."""

    def __init__(self, out: Path, queue: list[study.StudyRun], states: dict[str, str],
                 daemon: mps.Daemon | None, make_command: Callable[..., list[str]],
                 deadline: float | None):
        self.out, self.queue, self.states = out, queue, states
        self.daemon, self.make_command, self.deadline = daemon, make_command, deadline
        self.running: dict[str, subprocess.Popen] = {}
        self.history: list[dict] = []
        self.failed: list[str] = []
        self.restarts = 0
        self.stopping = False
        self.lock = threading.Lock()

    def work(self, slot: Worker) -> None:
        """Runs the queue's next run on ``slot`` until the queue is empty or the time is up."""
        while True:
            with self.lock:
                left = None if self.deadline is None else self.deadline - time.monotonic()
                if not self.queue or (left is not None and left <= 0):
                    return
                run = self.queue.pop(0)
            self._run(run, slot, left)

    def _run(self, run: study.StudyRun, slot: Worker, left: float | None) -> None:
        run_dir, log_path = self.out / run.name, self.out / "logs" / f"{run.name}.log"
        state = study.status(run_dir)
        if state == "pending" and run_dir.exists():  # killed before its first checkpoint
            shutil.rmtree(run_dir)
        env = {**os.environ, **slot.environ(), **(self.daemon.environ() if self.daemon else {})}
        entry = {"run": run.name, "worker": slot.name, "start": _now(), "from": state}
        with log_path.open("a") as log:
            process = subprocess.Popen(self.make_command(self.out, run, state, left),
                                       stdout=log, stderr=subprocess.STDOUT, env=env)
            with self.lock:
                self.running[run.name] = process
                if self.stopping:  # started as stop() ran: it would not have seen this one
                    process.terminate()
            code = process.wait()
        faulted = (code != 0 and self.daemon is not None
                   and mps.client_fault(study.tail(log_path, 16384)))
        with self.lock:
            self.running.pop(run.name)
            self.states[run.name] = study.status(run_dir)
            entry.update(end=_now(), exit=code, outcome=self.states[run.name])
            self.history.append(entry)
            if faulted and not self.stopping and self.restarts < MPS_RESTARTS:
                self.restarts += 1
                entry["outcome"] = "mps fault: run again"
                self.daemon.restart()
                self.queue.insert(0, run)
            elif code != 0:
                self.failed.append(run.name)

    def describe(self) -> str:
        with self.lock:
            done = sum(state == "done" for state in self.states.values())
            return f"done {done}, running {','.join(self.running) or '-'}, left {len(self.queue)}"

    def stop(self) -> None:
        """Starts no more runs and asks the running ones to stop: each checkpoints at its
        segment's end and exits."""
        with self.lock:
            self.stopping = True
            self.queue.clear()
            for process in self.running.values():
                process.terminate()


def _start_daemon(daemon: mps.Daemon | None, workers: list[Worker]
                  ) -> tuple[mps.Daemon | None, list[Worker]]:
    """``daemon`` started, and ``workers``; where it cannot start, no daemon and one worker
    per card, said in one line."""
    if daemon is None:
        return None, workers
    try:
        daemon.start()
    except mps.MPSError as error:
        print(f"ctjax: CUDA MPS could not start ({error}); running one program per card "
              "at a time", file=sys.stderr)
        return None, [Worker(gpu, None) for gpu in dict.fromkeys(w.gpu for w in workers)]
    return daemon, workers


def _watch(pool: _Pool, threads: list[threading.Thread], bar: tqdm, logged: Callable[[], int],
           poll_s: float) -> None:
    """Moves ``bar`` to the member-steps the runs have logged until every worker is done. The
    pace counts from the first learning row this call sees: before it, the runs only compiled
    and took their warm-ups."""
    paced_from = None  # (time, member-steps) of the first learning this call saw
    while any(thread.is_alive() for thread in threads):
        time.sleep(poll_s)
        now, so_far = time.monotonic(), logged()
        if paced_from is None and so_far > bar.n:
            paced_from = (now, so_far)
        shown = ([learning_pace(so_far - paced_from[1], now - paced_from[0], bar.total - so_far)]
                 if paced_from is not None and so_far > paced_from[1] else [])
        bar.set_postfix_str(", ".join([*shown, pool.describe()]), refresh=False)
        bar.update(so_far - bar.n)


def run_study(out: Path, planned: list[study.StudyRun], workers: list[Worker],
              time_limit: float | None = None, poll_s: float = 5.0,
              daemon: mps.Daemon | None = None,
              make_command: Callable[..., list[str]] = command) -> int:
    """Runs every unfinished run of ``planned`` under ``out`` on ``workers``, in the order
    given, under ``daemon`` (an MPS daemon, started here) where one is given; returns the exit
    status: 0 when no run failed."""
    began, started_at = time.monotonic(), _now()
    programs = {r.name: parse([*r.argv, "out=unused"]).program for r in planned}
    states = {r.name: study.status(out / r.name) for r in planned}
    (out / "logs").mkdir(parents=True, exist_ok=True)
    daemon, workers = _start_daemon(daemon, workers)
    pool = _Pool(out, [r for r in planned if states[r.name] != "done"], states, daemon,
                 make_command, None if time_limit is None else began + time_limit)
    logged = lambda: sum(learned(out / r.name, programs[r.name]) for r in planned)
    bar = tqdm(total=sum(learning_size(program) for program in programs.values()),
               initial=logged(), unit="member-step", unit_scale=True, dynamic_ncols=True,
               desc="study", bar_format=BAR_FORMAT)
    threads = [threading.Thread(target=pool.work, args=(slot,), daemon=True) for slot in workers]
    try:
        for thread in threads:
            thread.start()
        _watch(pool, threads, bar, logged, poll_s)
    except KeyboardInterrupt:
        pool.stop()
        for thread in threads:
            thread.join()
        raise
    finally:
        bar.close()
        if daemon is not None:
            daemon.stop()
        _record(out, started_at, time.monotonic() - began, workers, pool.history)
    done = [name for name, state in states.items() if state == "done"]
    print(f"ctjax: {len(done)} of {len(planned)} runs done under {out}")
    for name in pool.failed:
        print(f"ctjax: error: run {name} failed; see {out / 'logs' / (name + '.log')}; "
              "the next call resumes it", file=sys.stderr)
    if len(done) < len(planned) and not pool.failed:
        print(f"ctjax: continue with: python -m ctjax.reproduce table1 out={out}")
    return 1 if pool.failed else 0


def _record(out: Path, started_at: str, makespan_s: float, workers: list[Worker],
            history: list[dict]) -> None:
    """Appends this call to ``out/schedule.json``: its runs, workers and makespan."""
    path = out / "schedule.json"
    calls = json.loads(path.read_text()) if path.is_file() else []
    calls.append({"started": started_at, "makespan_s": round(makespan_s, 1),
                  "card": _first_gpu("name"),
                  "workers": [{"gpu": w.gpu, "memory_fraction": w.memory_fraction}
                              for w in workers], "runs": history})
    path.write_text(json.dumps(calls, indent=2) + "\n")


def learning_size(program: ProgramConfig) -> int:
    """The member-steps of a run's learning phase: its steps after the warm-up, every member."""
    return program.members * (program.steps - program.train.warmup)


def learned(run_dir: Path, program: ProgramConfig) -> int:
    """The member-steps of learning that the run in ``run_dir`` has logged."""
    if study.status(run_dir) == "done":
        return learning_size(program)
    steps = min(study.progress(run_dir), program.steps)
    return program.members * max(steps - program.train.warmup, 0)
