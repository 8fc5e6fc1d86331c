"""The study's runs as processes: each run of :mod:`ctjax.study.plan` is its own
``python -m ctjax.train`` process, finished runs are skipped and stopped ones resume from their
newest checkpoint. With several GPUs one process runs per GPU (``CUDA_VISIBLE_DEVICES``), else
one after another. Each process's output goes to ``out/logs/<run>.log``; one progress bar
counts the study's member-steps."""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
import threading
import time
from pathlib import Path

from tqdm import tqdm

from ctjax.config import parse
from ctjax.study import plan as study


def gpu_slots(requested: int | None, environ=os.environ) -> list[str | None]:
    """The ``CUDA_VISIBLE_DEVICES`` value of each worker: one per GPU, or ``[None]`` (one
    worker on whatever JAX finds) when there is no GPU or one."""
    visible = environ.get("CUDA_VISIBLE_DEVICES")
    if visible is not None:
        ids = [i for i in visible.split(",") if i.strip()]
    elif shutil.which("nvidia-smi"):
        listing = subprocess.run(["nvidia-smi", "-L"], capture_output=True, text=True)
        ids = [str(i) for i, line in enumerate(listing.stdout.splitlines())
               if line.startswith("GPU")]
    else:
        ids = []
    if requested:
        ids = ids[:requested]
    return [*ids] if len(ids) > 1 else [None]


def _command(out: Path, run: study.StudyRun, state: str, time_limit: float | None) -> list[str]:
    run_dir = out / run.name
    args = [f"resume={run_dir}"] if state == "stopped" else [*run.argv, f"out={run_dir}"]
    if time_limit is not None:
        args.append(f"time_limit={max(time_limit, 1):.0f}")
    return [sys.executable, "-m", "ctjax.train", *args]


def run_study(out: Path, planned: list[study.StudyRun], slots: list[str | None],
              time_limit: float | None = None, poll_s: float = 5.0) -> int:
    """Runs every unfinished run of ``planned`` under ``out``; returns the exit status."""
    began = time.monotonic()
    sizes = {r.name: _member_steps(r) for r in planned}
    states = {r.name: study.status(out / r.name) for r in planned}
    queue = [r for r in planned if states[r.name] != "done"]
    running: dict[str, int] = {}
    failed: list[str] = []
    lock = threading.Lock()
    (out / "logs").mkdir(parents=True, exist_ok=True)

    def worker(slot: str | None):
        while True:
            with lock:
                left = None if time_limit is None else time_limit - (time.monotonic() - began)
                if not queue or (left is not None and left <= 0):
                    return
                run = queue.pop(0)
                running[run.name] = 0
            run_dir = out / run.name
            state = study.status(run_dir)
            if state == "pending" and run_dir.exists():  # killed before its first checkpoint
                shutil.rmtree(run_dir)
            env = dict(os.environ)
            if slot is not None:
                env["CUDA_VISIBLE_DEVICES"] = slot
            with (out / "logs" / f"{run.name}.log").open("a") as log:
                code = subprocess.run(_command(out, run, state, left), stdout=log,
                                      stderr=subprocess.STDOUT, env=env).returncode
            with lock:
                running.pop(run.name)
                states[run.name] = study.status(run_dir)
                if code != 0:
                    failed.append(run.name)

    total = sum(sizes.values())
    logged = lambda: sum(sizes[r.name] * _fraction(out, r) for r in planned)
    bar = tqdm(total=total, initial=logged(), unit="member-step", unit_scale=True,
               dynamic_ncols=True, desc="study")
    threads = [threading.Thread(target=worker, args=(slot,), daemon=True) for slot in slots]
    for thread in threads:
        thread.start()
    while any(thread.is_alive() for thread in threads):
        time.sleep(poll_s)
        with lock:
            done = sum(state == "done" for state in states.values())
            bar.set_postfix_str(f"done {done}, running {','.join(running) or '-'}, "
                                f"left {len(queue)}", refresh=False)
        bar.update(logged() - bar.n)
    bar.close()
    done = [name for name, state in states.items() if state == "done"]
    print(f"ctjax: {len(done)} of {len(planned)} runs done under {out}")
    for name in failed:
        print(f"ctjax: error: run {name} failed; see {out / 'logs' / (name + '.log')}",
              file=sys.stderr)
    if len(done) < len(planned) and not failed:
        print(f"ctjax: continue with: python -m ctjax.reproduce table1 out={out}")
    return 1 if failed else 0


def _member_steps(run: study.StudyRun) -> int:
    program = parse([*run.argv, "out=unused"]).program
    return len(program.variants) * program.seeds * program.steps


def _fraction(out: Path, run: study.StudyRun) -> float:
    if study.status(out / run.name) == "done":
        return 1.0
    steps = parse([*run.argv, "out=unused"]).program.steps
    return min(study.progress(out / run.name) / steps, 1.0)
