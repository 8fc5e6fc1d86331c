"""The host loop around the compiled programs: the run directory, logs, checkpoints, stopping
and the summary.

A run directory holds:
- ``config.json``: the resolved config, every key as ``dotted.key: value``;
- ``members.csv``: member, seed, variant;
- ``eval.csv``: one row per (step, member): seed, variant, return mean and std over episodes;
- ``train.csv``: one row per (segment, member): losses, alpha, beta, mean distance, counts;
- ``checkpoints/``: the last ``checkpoint.keep`` orbax checkpoints of the whole train state;
- ``summary.json``: the last evaluation's returns per member and per variant (the study's
  score averages the final window of ``eval.csv`` instead), whether the run finished, timing
  and the device; written when the run ends and when it stops early.

:func:`run` runs it in three steps, :func:`prepare`, :func:`loop` and :func:`finish`, and
reports progress through a callback, ``progress(step, info)``, where ``info["event"]`` is
``"start"``, ``"learning"`` (the first learning chunk is about to run), ``"segment"`` (one
ended, with its ``phase``, ``length``, ``seconds`` and its logged ``train_rows`` and
``eval_rows``), ``"compiled"`` or ``"end"``. A run stops early at a checkpoint at the first
segment end after ``stop_after`` env steps, after ``time_limit`` seconds, or when
``should_stop()`` names a reason (the command line's Ctrl-C).
"""

from __future__ import annotations

import csv
import dataclasses
import functools
import json
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable

import jax
import numpy as np

from ctjax import checkpoint, devices, programs, tracking
from ctjax import config as configuration
from ctjax.config import Config, ConfigError
from ctjax.logs import EVAL_COLUMNS, TRAIN_COLUMNS, Table, log_segment
from ctjax.members import Member
from ctjax.schedule import schedule
from ctjax.settings import ProgramConfig
from ctjax.tasks import physics
from ctjax.tasks.interface import Env
from ctjax.trainer import diverged, make_trainer

EVALUATE = ("evaluate", None)
Progress = Callable[[int, dict], None]


def check_out_dir(out: str) -> None:
    path = Path(out)
    if path.exists() and (not path.is_dir() or any(path.iterdir())):
        raise ConfigError(f"out={out!r} already exists and is not empty; allowed: a new or "
                          "empty directory")


@functools.lru_cache(maxsize=4)
def _programs(program: ProgramConfig, env: Env | None = None):
    """The trainer and a cache of its compiled programs for one ``ProgramConfig`` (on ``env``
    where given): runs in one process with the same program (a notebook's, a test's) reuse
    them."""
    return make_trainer(program, env=env), {}


@dataclass
class Prepared:
    """A run ready for its loop: members, programs compiling, the state and the logs."""

    config: Config
    members: list[Member]
    out: Path
    params: Any
    state: Any
    start: int
    identity: dict
    compiling: programs.Compiling
    eval_log: Table
    train_log: Table
    writes: bool
    devices: int


def with_physics_resolved(config: Config) -> Config:
    """``config`` with ``physics.impl`` as it runs here (``auto`` resolved to ``jax`` or
    ``warp``), so that the run directory records the physics in use."""
    impl = physics.resolve(config.program.physics.impl, config.program.env,
                           members=config.program.members)
    program = dataclasses.replace(
        config.program, physics=dataclasses.replace(config.program.physics, impl=impl))
    return dataclasses.replace(config, program=program)


def prepare(config: Config, env: Env | None = None) -> Prepared:
    """Expands the members, starts the compiles, restores or initialises the state, and
    opens the run directory (writing only once the config has been checked); ``env``, where
    given, is trained on instead of the task the config names."""
    config = with_physics_resolved(config)
    program, resume = config.program, config.run.resume is not None
    out = Path(config.run.out)
    if not resume:
        check_out_dir(config.run.out)
    trainer, compiled = _programs(program, env)
    members, sharding, params, like = programs.build(trainer, program, config.run.seed)
    identity = checkpoint.identity(program, len(members), like)
    writes = devices.is_first_process()
    if resume:
        state, meta = checkpoint.restore(out, like, identity)
        start, rows = meta["step"], meta["rows"]
    else:
        state, start, rows = None, 0, {"eval": None, "train": None}
    needed = {(phase, length) for phase, length, end in schedule(program) if end > start}
    if any(phase == "learn" for phase, _ in needed):
        needed.add(EVALUATE)
    if not resume:
        needed.add(("init", None))
    compiling = programs.Compiling(trainer, needed, like, params, sharding, compiled)
    if writes:
        out.mkdir(parents=True, exist_ok=True)
        (out / "config.json").write_text(json.dumps(configuration.flatten(config), indent=2) + "\n")
        if not resume:
            with (out / "members.csv").open("w", newline="") as file:
                writer = csv.writer(file)
                writer.writerow(["member", "seed", "variant"])
                writer.writerows([m.index, m.seed, m.variant] for m in members)
    if not resume:
        state = compiling.get(("init", None))(params)
    return Prepared(config, members, out, params, state, start, identity, compiling,
                    Table(out / "eval.csv", EVAL_COLUMNS, rows["eval"], writes),
                    Table(out / "train.csv", TRAIN_COLUMNS, rows["train"], writes), writes,
                    sharding.mesh.size)


def _ready(tree) -> None:
    """Waits for ``tree``'s arrays in short sleeps, so that signal handlers run meanwhile."""
    leaves = [leaf for leaf in jax.tree.leaves(tree) if hasattr(leaf, "is_ready")]
    while not all(leaf.is_ready() for leaf in leaves):
        time.sleep(0.02)


def loop(prepared: Prepared, progress: Progress, should_stop: Callable[[], str | None]) -> dict:
    """Runs every segment left, logging and checkpointing; returns how it went:
    ``{"step", "stopped" (a reason or None), "run_s", "eval_overflow"}`` (the evaluation
    steps of this call whose physics overflowed)."""
    config, compiling, began = prepared.config, prepared.compiling, time.monotonic()
    program, run_settings = config.program, config.run
    who = [{"member": m.index, "seed": m.seed, "variant": m.variant} for m in prepared.members]
    state, run_s, step, stopped = prepared.state, 0.0, prepared.start, None
    eval_overflow = 0
    last_saved, saved_at, learning_started = prepared.start, began, False
    for phase, length, end in schedule(program):
        if end <= prepared.start:
            continue
        was_done = compiling.done
        program_of_phase = compiling.get((phase, length))
        if phase == "learn" and not learning_started:
            progress(step, {"event": "learning"})
            learning_started = True
        started, waited = time.perf_counter(), compiling.waited_s
        state, metrics = program_of_phase(state, prepared.params)
        if phase == "learn":
            evaluate = compiling.get(EVALUATE, running=metrics)  # may compile beside the chunk
            metrics = {**metrics, **evaluate(state.agent, state.eval_key)}
        _ready(metrics)
        metrics = devices.fetch(metrics)
        eval_overflow += int(np.sum(metrics.get("eval_overflow", 0)))
        if compiling.done and not was_done:
            progress(step, {"event": "compiled", "compile_s": compiling.compile_s,
                            "compile_wait_s": compiling.waited_s})
        seconds = time.perf_counter() - started - (compiling.waited_s - waited)
        train_rows, eval_rows = log_segment(prepared.train_log, prepared.eval_log, who, phase,
                                            end, metrics)
        step = end
        run_s += seconds
        progress(end, {"event": "segment", "phase": phase, "length": length,
                       "members": len(who), "seconds": seconds,
                       "train_rows": train_rows, "eval_rows": eval_rows})
        now = time.monotonic()
        stopped = None
        if end < program.steps:
            if run_settings.stop_after is not None and end >= run_settings.stop_after:
                stopped = f"stop_after={run_settings.stop_after}"
            elif run_settings.time_limit is not None and now - began >= run_settings.time_limit:
                stopped = f"time_limit={run_settings.time_limit:g} s"
            else:
                stopped = should_stop()
        due = (end - last_saved >= run_settings.checkpoint.every
               or now - saved_at >= run_settings.checkpoint.every_s)
        if end == program.steps or stopped or due:
            meta = {"step": end, "identity": prepared.identity,
                    "rows": {"eval": prepared.eval_log.rows, "train": prepared.train_log.rows}}
            checkpoint.save(prepared.out, end, state, meta, run_settings.checkpoint.keep)
            last_saved, saved_at = end, time.monotonic()
        if stopped:
            break
    prepared.state = state
    prepared.eval_log.close()
    prepared.train_log.close()
    return {"step": step, "stopped": stopped, "run_s": run_s, "eval_overflow": eval_overflow}


def finish(prepared: Prepared, outcome: dict) -> dict | None:
    """Writes ``summary.json`` (also for a run that stopped early) and returns it."""
    health = devices.fetch({"nonfinite": prepared.state.env.nonfinite,  # by every process
                            "overflow": prepared.state.env.overflow,
                            "diverged": jax.jit(jax.vmap(diverged))(prepared.state)})
    if not prepared.writes:
        return None
    members, program = prepared.members, prepared.config.program
    timing = {"compile_s": round(prepared.compiling.compile_s, 2),
              "compile_wait_s": round(prepared.compiling.waited_s, 2),
              "run_s": round(outcome["run_s"], 2),
              "member_steps_per_s": len(members) * (outcome["step"] - prepared.start)
              / max(outcome["run_s"], 1e-9),
              "resumed_at": prepared.start, "devices": prepared.devices}
    summary = _summary(program, members, prepared.out, health, timing)
    summary.update(finished=outcome["stopped"] is None, step=outcome["step"],
                   stopped=outcome["stopped"],
                   overflow={"train_steps": int(np.sum(health["overflow"])),
                             "eval_steps": outcome["eval_overflow"]})
    (prepared.out / "summary.json").write_text(json.dumps(summary, indent=2) + "\n")
    return summary


def run(config: Config, progress: Progress | None = None,
        should_stop: Callable[[], str | None] = lambda: None, env: Env | None = None) -> Path:
    """Trains every member of ``config`` (or resumes ``config.run.resume``) and returns the run
    directory; ``summary.json`` there says whether it finished (``finished``) or where and why
    it stopped (``step``, ``stopped``). ``env`` (a :class:`ctjax.tasks.interface.Env`) replaces
    the task that ``config`` names: a task of one's own, or a test's toy."""
    tracking.require(config.run.log.wandb)
    prepared = prepare(config, env)
    progress = _with_tracking(progress or (lambda step, info: None), prepared)
    progress(prepared.start, {"event": "start", "members": len(prepared.members),
                              "steps": config.program.steps, "out": prepared.out.absolute(),
                              "compiling": prepared.compiling.missing})
    outcome = loop(prepared, progress, should_stop)
    summary = finish(prepared, outcome)
    progress(outcome["step"], {"event": "end", "summary": summary, **outcome})
    return prepared.out


def _with_tracking(progress: Progress, prepared: Prepared) -> Progress:
    """``progress``, and the run's trackers (``log.*``) fed from the same events."""
    log = prepared.config.run.log
    trackers = []
    if prepared.writes and log.tensorboard:
        trackers.append(tracking.TensorBoard(prepared.out / "tensorboard"))
    if prepared.writes and log.wandb:
        trackers.append(tracking.WandB(log.wandb, prepared.out,
                                       configuration.flatten(prepared.config)))
    if not trackers:
        return progress
    tracked = tracking.listener(trackers)
    return lambda step, info: (progress(step, info), tracked(step, info))


def _summary(program, members, out, health, timing) -> dict:
    last = {}
    if (out / "eval.csv").is_file():
        with (out / "eval.csv").open(newline="") as file:
            last = {int(r["member"]): r for r in csv.DictReader(file)}
    final = [{"member": m.index, "seed": m.seed, "variant": m.variant,
              "step": int(last[m.index]["step"]),
              "return_mean": float(last[m.index]["return_mean"]),
              "return_std": float(last[m.index]["return_std"]),
              "nonfinite": int(health["nonfinite"][m.index]),
              "overflow": int(health["overflow"][m.index]),
              "diverged": bool(health["diverged"][m.index])}
             for m in members if m.index in last]
    per_variant = {}
    for row in final:
        per_variant.setdefault(row["variant"], []).append(row["return_mean"])
    device = jax.devices()[0]
    memory = device.memory_stats() or {}
    return {
        "env": program.env, "steps": program.steps, "members": len(members), "final": final,
        "diverged_members": [row["member"] for row in final if row["diverged"]],
        "variants": {label: {"seeds": len(v), "return_mean": float(np.mean(v)),
                             "return_std": float(np.std(v))} for label, v in per_variant.items()},
        "physics": {"impl": program.physics.impl, "iterations": program.physics.iterations,
                    "ls_iterations": program.physics.ls_iterations},
        "versions": physics.versions(),
        "timing": {**timing, "device": device.device_kind, "platform": device.platform,
                   "jax": jax.__version__, "peak_device_bytes": memory.get("peak_bytes_in_use")},
    }


def use_compilation_cache(directory: Path = Path.home() / ".cache" / "ctjax" / "xla") -> None:
    """Keeps compiled programs on disk, so that a run of the same shapes (another seed, a
    resume) skips most of its compile; JAX's own ``JAX_COMPILATION_CACHE_DIR`` wins."""
    if not jax.config.jax_compilation_cache_dir:
        jax.config.update("jax_compilation_cache_dir", str(directory))
