"""The thin shell around the compiled program: config, run directory, logs, checkpoints,
progress and summary.

A run directory holds (DESIGN §4):
- ``config.json``: the resolved config, every key as ``dotted.key: value``;
- ``members.csv``: member, seed, variant;
- ``eval.csv``: one row per (step, member): seed, variant, return mean and std over episodes;
- ``train.csv``: one row per (chunk, member): losses, alpha, beta, mean distance, counts;
- ``checkpoints/``: the last ``checkpoint.keep`` orbax checkpoints of the whole train state;
- ``compile.jsonl``: one line per process of the run (a resume adds one): the step it started
  at, its compile time, the part of it the run waited for, and per program where it went;
- ``summary.json``: final returns per member and per variant, timing and the device.

``resume=DIR`` continues from the newest complete checkpoint (``steps=`` may extend the run);
``stop_after=N`` checkpoints at the first chunk end at or after N env steps and exits 0;
``time_limit=S`` does the same at the first chunk end after S seconds.
"""

from __future__ import annotations

import csv
import dataclasses
import functools
import json
import sys
import time
from pathlib import Path

import jax
import numpy as np
from tqdm import tqdm

from ctjax import checkpoint, programs
from ctjax import config as configuration
from ctjax import devices
from ctjax.config import Config, ConfigError, schedule
from ctjax.logs import EVAL_COLUMNS, TRAIN_COLUMNS, Table, log_segment
from ctjax.members import expand
from ctjax.train import diverged, make_trainer, merged_warmup

RESUMABLE = ("steps", "devices")  # keys that resume= may change
EVALUATE = ("evaluate", None)


def check_out_dir(out: str) -> None:
    path = Path(out)
    if path.exists() and (not path.is_dir() or any(path.iterdir())):
        raise ConfigError(f"out={out!r} already exists and is not empty; allowed: a new or "
                          "empty directory")


def _as_override(key: str, value) -> str:
    if value is None:
        return f"{key}=none"
    if isinstance(value, list):
        return f"{key}=[{','.join(str(v) for v in value)}]"
    return f"{key}={str(value).lower() if isinstance(value, bool) else value}"


def resumed_config(run_dir: Path, overrides: list[str]) -> Config:
    """The saved config of ``run_dir`` with the few overrides a resume may make."""
    saved_path = run_dir / "config.json"
    if not saved_path.is_file():
        raise ConfigError(f"resume={str(run_dir)!r} has no config.json; allowed: a ctjax run "
                          "directory")
    for override in overrides:
        key = override.partition("=")[0]
        if key not in RESUMABLE:
            raise ConfigError(f"{key} cannot change on resume; allowed: "
                              f"{', '.join(RESUMABLE)}, stop_after, time_limit")
    saved = json.loads(saved_path.read_text())
    args = [_as_override(k, v) for k, v in saved.items()] + [f"out={run_dir}"]
    cfg = configuration.parse(args + overrides)
    if cfg.steps < saved["steps"]:
        raise ConfigError(f"steps={cfg.steps} is below the run's steps={saved['steps']}; "
                          "allowed: the same or more")
    if cfg.steps > saved["steps"]:  # the buffer keeps the capacity it was made with
        capacity = min(saved["train.buffer_size"], saved["steps"])
        cfg = configuration.parse(args + overrides + [f"train.buffer_size={capacity}"])
    return cfg


def program_config(cfg: Config) -> Config:
    """``cfg`` without the settings no program depends on: the seed (data), the run directory
    and when checkpoints are taken."""
    return dataclasses.replace(cfg, seed=0, out="", checkpoint=configuration.CheckpointConfig())


@functools.lru_cache(maxsize=4)
def _programs(static: Config, members: int):
    """The trainer, the member sharding and a cache of its compiled programs for one
    :func:`program_config`; runs in one process that differ only in what it leaves out (a
    notebook's, a test's) reuse them."""
    return make_trainer(static), devices.member_sharding(members, static.devices), {}


def run(cfg: Config, progress: bool = True, stop_after: int | None = None,
        resume: bool = False, time_limit: float | None = None) -> dict | None:
    """Trains every member of ``cfg`` and writes the run directory; returns the summary, or
    None when ``stop_after`` (env steps) or ``time_limit`` (seconds of this call) stopped the
    run early, at a checkpoint."""
    began = time.monotonic()
    members = expand(cfg)
    trainer, sharding, compiled = _programs(program_config(cfg), len(members))
    params, like = programs.placed(trainer, members, sharding)
    out = Path(cfg.out)
    identity = checkpoint.identity(cfg, len(members), like)
    writes = jax.process_index() == 0
    if resume:
        state, meta = checkpoint.restore(out, like, identity)
        start, rows = meta["step"], meta["rows"]
    else:
        start, rows = 0, {"eval": None, "train": None}

    flat = configuration.flatten(cfg)
    if writes:
        print("ctjax: resolved config\n" + "\n".join(f"  {k}={v}" for k, v in flat.items()))
    needed = {programs.program_key(phase, length)
              for phase, length, end in schedule(cfg) if end > start}
    if any(phase == "learn" for phase, _ in needed):
        needed.add(EVALUATE)
    if not resume:
        needed.add(("init", None))
    missing = programs.in_lowering_order(needed - compiled.keys())
    if writes and missing:  # a first compile takes tens of seconds: say what the pause is
        cache = jax.config.jax_compilation_cache_dir
        names = [_program_name(cfg, key) for key in missing]
        print(f"ctjax: compiling {', '.join(names)}"
              + (f" (cached in {cache} for repeat runs)" if cache else "")
              + "; each phase starts once its program is ready", flush=True)
    compiling = programs.Compiling(trainer, needed, like, params, sharding, compiled)

    if not resume:
        if writes:
            out.mkdir(parents=True, exist_ok=True)
            with (out / "members.csv").open("w", newline="") as file:
                writer = csv.writer(file)
                writer.writerow(["member", "seed", "variant"])
                writer.writerows([m.index, m.seed, m.variant] for m in members)
        state = compiling.get(("init", None))(params)
    if writes:
        (out / "config.json").write_text(json.dumps(flat, indent=2) + "\n")
    eval_log = Table(out / "eval.csv", EVAL_COLUMNS, rows["eval"], writes)
    train_log = Table(out / "train.csv", TRAIN_COLUMNS, rows["train"], writes)
    who = [{"member": m.index, "seed": m.seed, "variant": m.variant} for m in members]

    run_seconds, last_saved = 0.0, start
    bar = tqdm(total=len(members) * cfg.steps, initial=len(members) * start,
               unit="member-step", unit_scale=True, disable=not (progress and writes),
               dynamic_ncols=True)
    for phase, length, end in schedule(cfg):
        if end <= start:
            continue
        waited, was_done = compiling.waited_s, compiling.done
        started = time.perf_counter()
        program = compiling.get(programs.program_key(phase, length))
        if phase == "warmup":
            state, summaries = programs.warmed_up(
                program, state, params, length, lambda: compiling.autotuning("learn"))
            metrics = merged_warmup(devices.fetch(summaries))
        else:
            state, metrics = program(state, params)
            evaluate = compiling.get(EVALUATE, running=metrics)  # may compile beside the chunk
            metrics = devices.fetch({**metrics, **evaluate(state.agent, state.eval_key)})
        wait = compiling.waited_s - waited
        run_seconds += time.perf_counter() - started - wait
        _leave_out(bar, wait)
        if writes and compiling.done and not was_done:
            bar.write(f"ctjax: compiled in {compiling.compile_s:.1f} s, of which the run "
                      f"waited {compiling.waited_s:.1f} s")
        log_segment(bar, train_log, eval_log, who, phase, length, end, metrics)
        out_of_time = time_limit is not None and time.monotonic() - began >= time_limit
        stopping = end < cfg.steps and (out_of_time or (stop_after is not None
                                                        and stop_after <= end))
        saving = end == cfg.steps or stopping or end - last_saved >= cfg.checkpoint.every
        if saving:
            meta = {"step": end, "rows": {"eval": eval_log.rows, "train": train_log.rows},
                    "identity": identity}
            checkpoint.save(out, end, state, meta, cfg.checkpoint.keep)
            last_saved = end
        if stopping:
            bar.close()
            if writes:
                _log_compile(out, start, compiling)
            reason = f"time_limit={time_limit:g} s" if out_of_time else f"stop_after={stop_after}"
            print(f"ctjax: stopped at step {end} ({reason}); continue with: "
                  f"python -m ctjax.train resume={out}")
            return None
    bar.close()
    eval_log.close()
    train_log.close()

    health = devices.fetch({"nonfinite": state.env.nonfinite,  # gathered by every process
                            "diverged": jax.jit(jax.vmap(diverged))(state)})
    if not writes:
        return None
    timing = {**_log_compile(out, start, compiling), "run_s": round(run_seconds, 2),
              "member_steps_per_s": len(members) * (cfg.steps - start) / max(run_seconds, 1e-9),
              "resumed_at": start, "devices": sharding.mesh.size}
    summary = _summary(cfg, members, out, health, timing)
    (out / "summary.json").write_text(json.dumps(summary, indent=2) + "\n")
    print(f"ctjax: {len(members)} members x {cfg.steps} steps, compile "
          f"{compiling.compile_s:.1f} s (waited {compiling.waited_s:.1f} s), "
          f"{summary['timing']['member_steps_per_s']:.0f} member-steps/s; wrote {out}")
    return summary


def _log_compile(out: Path, start: int, compiling: programs.Compiling) -> dict:
    """Appends this process's compile timing, as it stands when the process ends its run or
    stops, to ``compile.jsonl`` and returns it for ``summary.json``: a run stopped and resumed
    keeps every process's, where ``summary.json`` has only the last one's. A process stopped
    before its last compile was fetched says so (``all_compiled``): its ``compile_s`` then ends
    at the last one fetched."""
    timing = {"compile_s": round(compiling.compile_s, 2),
              "compile_wait_s": round(compiling.waited_s, 2), "programs": compiling.timeline()}
    line = {"resumed_at": start, "all_compiled": compiling.done, **timing}
    with (out / "compile.jsonl").open("a") as file:
        file.write(json.dumps(line) + "\n")
    return timing


def _program_name(cfg: Config, key: tuple) -> str:
    phase, length = key
    if length is None:
        return phase
    count = programs.warmup_pieces(cfg.train.warmup)[0] if phase == "warmup" else 1
    return f"{phase} ({count} x {length} steps)" if count > 1 else f"{phase} ({length} steps)"


def _leave_out(bar: tqdm, seconds: float) -> None:
    """Takes ``seconds`` spent waiting for the compiler out of the bar's elapsed time, rate and
    ETA (as ``tqdm.unpause`` does for the time since its last update)."""
    if seconds > 0 and not bar.disable:
        bar.start_t += seconds
        bar.last_print_t += seconds


def _summary(cfg, members, out, health, timing) -> dict:
    with (out / "eval.csv").open(newline="") as file:
        last = {int(r["member"]): r for r in csv.DictReader(file)}
    final = [{"member": m.index, "seed": m.seed, "variant": m.variant,
              "step": int(last[m.index]["step"]),
              "return_mean": float(last[m.index]["return_mean"]),
              "return_std": float(last[m.index]["return_std"]),
              "nonfinite": int(health["nonfinite"][m.index]),
              "diverged": bool(health["diverged"][m.index])}
             for m in members]
    per_variant = {}
    for row in final:
        per_variant.setdefault(row["variant"], []).append(row["return_mean"])
    device = jax.devices()[0]
    memory = device.memory_stats() or {}
    return {
        "env": cfg.env, "steps": cfg.steps, "members": len(members), "final": final,
        "diverged_members": [row["member"] for row in final if row["diverged"]],
        "variants": {label: {"seeds": len(v), "return_mean": float(np.mean(v)),
                             "return_std": float(np.std(v))} for label, v in per_variant.items()},
        "timing": {**timing, "device": device.device_kind, "platform": device.platform,
                   "jax": jax.__version__, "peak_device_bytes": memory.get("peak_bytes_in_use")},
    }


CONTROL = ("resume", "stop_after", "time_limit")  # how this call runs, not what it trains


def _control(argv: list[str]) -> tuple[dict, list[str]]:
    """Splits off the run-control arguments ``resume=``, ``stop_after=`` and ``time_limit=``."""
    control = {a.partition("=")[0]: a.partition("=")[2] for a in argv
               if a.partition("=")[0] in CONTROL}
    rest = [a for a in argv if a.partition("=")[0] not in CONTROL]
    return control, rest


def _positive(control: dict, key: str, kind: type):
    if key not in control:
        return None
    text = control[key]
    try:
        value = kind(text)
    except ValueError:
        value = 0
    if value <= 0:
        unit = "env steps" if kind is int else "seconds"
        raise ConfigError(f"{key}={text!r} is not allowed; allowed: a positive "
                          f"{'integer' if kind is int else 'number'} ({unit})")
    return value


def use_compilation_cache(directory: Path = Path.home() / ".cache" / "ctjax" / "xla") -> None:
    """Keeps compiled programs on disk, so that a run of the same shapes (another seed, a
    resume) skips most of its compile; JAX's own ``JAX_COMPILATION_CACHE_DIR`` wins."""
    if not jax.config.jax_compilation_cache_dir:
        jax.config.update("jax_compilation_cache_dir", str(directory))


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    devices.join_hosts()
    use_compilation_cache()
    control, rest = _control(argv)
    try:
        stop_after = _positive(control, "stop_after", int)
        time_limit = _positive(control, "time_limit", float)
        if "resume" in control:
            cfg = resumed_config(Path(control["resume"]), rest)
        else:
            cfg = configuration.parse(rest)
            check_out_dir(cfg.out)
        run(cfg, stop_after=stop_after, resume="resume" in control, time_limit=time_limit)
    except ConfigError as error:
        print(f"ctjax: error: {error}", file=sys.stderr)
        return 2
    return 0
