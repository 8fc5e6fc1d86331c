"""Runs, resumes and reports the paper's study.

    python -m ctjax.reproduce table1 out=runs/paper seeds=10          # every run, or the rest
    python -m ctjax.reproduce table1 out=runs/paper envs=hopper,ant learners=sac time_limit=540
    python -m ctjax.reproduce table1 out=runs/gym envs=gym/hopper,gym/ant learners=sac
    python -m ctjax.reproduce report runs/paper                        # no GPU needed

``table1`` writes ``manifest.json`` in ``out`` and runs each run of :mod:`ctjax.study` as its
own ``python -m ctjax.train`` process: finished runs are skipped, stopped ones resume from
their newest checkpoint. With several GPUs it runs one process per GPU
(``CUDA_VISIBLE_DEVICES``), else one after another. Each process's output goes to
``out/logs/<run>.log``; one progress bar counts the study's member-steps. Other ``key=value``
arguments are passed to every run (e.g. ``steps=2000`` for a smoke test). ``time_limit=S``
checkpoints every run still going after S seconds and starts no new one, so that a lease of a
few minutes can carry the study forward; call again to continue.

``report DIR`` builds the tables and figures of :mod:`ctjax.report` from the runs' logs alone.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
import threading
import time
from pathlib import Path

from tqdm import tqdm

from ctjax import study
from ctjax.config import ConfigError, parse

OWN_KEYS = ("out", "seeds", "envs", "learners", "time_limit", "gpus")


def _split(argv: list[str]) -> tuple[dict, tuple[str, ...]]:
    own, extra = {}, []
    for arg in argv:
        key, sep, value = arg.partition("=")
        if not sep:
            raise ConfigError(f"{arg!r} is not key=value; e.g. out=runs/paper seeds=10")
        if key in OWN_KEYS:
            own[key] = value
        else:
            extra.append(arg)
    return own, tuple(extra)


def _names(own: dict, key: str, default: tuple[str, ...],
           allowed: tuple[str, ...] | None = None) -> tuple[str, ...]:
    allowed = allowed or default
    names = tuple(n for n in own.get(key, ",".join(default)).split(",") if n)
    unknown = [n for n in names if n not in allowed]
    if unknown or not names:
        raise ConfigError(f"{key}={own.get(key)!r} is not allowed; allowed: a comma-separated "
                          f"subset of {','.join(allowed)}")
    return names


def _number(own: dict, key: str, kind: type, default):
    if key not in own:
        return default
    try:
        value = kind(own[key])
    except ValueError:
        value = -1
    if value < 0 or (kind is int and key == "seeds" and value == 0):
        raise ConfigError(f"{key}={own[key]!r} is not allowed; allowed: a positive "
                          f"{'integer' if kind is int else 'number'}")
    return value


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


def table1(argv: list[str]) -> int:
    own, extra = _split(argv)
    if "out" not in own:
        raise ConfigError("out= is required; e.g. out=runs/paper")
    out = Path(own["out"])
    envs = _names(own, "envs", study.ENVS, study.ENVS + study.GYM_ENVS)
    learners = _names(own, "learners", study.LEARNERS)
    seeds = _number(own, "seeds", int, 10)
    time_limit = _number(own, "time_limit", float, None)
    planned = study.runs(envs, learners, seeds, extra)
    for run in planned:  # every run's config is checked before any starts
        parse([*run.argv, "out=unused"])
    try:
        study.write_manifest(out, "table1", planned)
    except ValueError as error:
        raise ConfigError(str(error)) from None
    return run_study(out, planned, gpu_slots(_number(own, "gpus", int, 0)), time_limit)


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    try:
        if argv[:1] == ["table1"]:
            return table1(argv[1:])
        if argv[:1] == ["report"] and len(argv) >= 2:
            from ctjax import report

            return report.main(argv[1:])
        raise ConfigError("usage: python -m ctjax.reproduce table1 out=DIR [key=value ...] | "
                          "report DIR")
    except ConfigError as error:
        print(f"ctjax: error: {error}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    raise SystemExit(main())
