"""Throughput, compile time and memory of ctjax on one accelerator, Brax's SAC beside it, the
solver's fidelity against its speed, and where the time of a step goes.

A member-step is one env step plus one gradient update for one member. Every part writes one
JSON file under ``--out`` (rows appended as they finish, so a run cut short keeps its rows);
each file records the card, commit, date and versions. Nothing here uses a compilation cache:
compile times are cold.

    python experiments/bench.py throughput --env hopper --algo sac_ct --members 1,8,16 --out D
    python experiments/bench.py throughput --env gym/hopper --members 90 --chunk 1000 \
        --set physics.iterations=2 physics.ls_iterations=6 --out D
    python experiments/bench.py brax --env hopper --out D
    python experiments/bench.py solver --env hopper,walker --settings 1x4,2x6,xml --out D
    python experiments/bench.py solver --env gym/hopper,gym/ant --settings xml,4x10,2x6 --out D
    python experiments/bench.py stages --env hopper --members 16 --out D
    python experiments/bench.py compile --env hopper --members 16 --out D
    python experiments/bench.py tracking --members 20,90 --out D

``--deadline T`` (Unix seconds, e.g. ``$(( $(date +%s) + 480 ))`` shared by the commands of one
shell line) skips the rows that would start after T, so that a lease's 10-minute commands end in
time; a skipped row is printed as such.
"""

from __future__ import annotations

import argparse
import dataclasses
import datetime
import json
import os
import platform
import subprocess
import time
from functools import partial
from pathlib import Path

import jax
import jax.numpy as jnp
import numpy as np

from ctjax import buffer as replay
from ctjax import config, logs, programs, settings, tasks, trainer, transitions
from ctjax.tasks import brax_mjx, interface, physics


def _host_cpu() -> str:
    """The host's CPU model: XLA compiles on it, and compile times differ by host as much as
    twofold on the same card."""
    try:
        lines = Path("/proc/cpuinfo").read_text().splitlines()
    except OSError:
        return platform.processor()
    return next((line.split(":", 1)[1].strip() for line in lines
                 if line.startswith("model name")), platform.processor())


def provenance() -> dict:
    commit = os.environ.get("CTJAX_COMMIT") or subprocess.run(
        ["git", "rev-parse", "--short", "HEAD"], capture_output=True, text=True).stdout.strip()
    versions = physics.versions()
    return {"card": jax.devices()[0].device_kind, "devices": jax.device_count(),
            "platform": jax.devices()[0].platform, "commit": commit or "unknown",
            "date": datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds"),
            "host_cpu": _host_cpu(), "host_cores": os.cpu_count(),
            "python": platform.python_version(), "versions": versions,
            "xla_flags": os.environ.get("XLA_FLAGS", "")}


class Results:
    """One JSON file: the provenance, the command's arguments and the rows so far."""

    def __init__(self, out: Path, name: str, args: argparse.Namespace):
        out.mkdir(parents=True, exist_ok=True)
        self.path = out / f"{settings.env_file_name(name)}.json"
        self.data = {**provenance(), "part": name,
                     "args": {k: str(v) if isinstance(v, Path) else v
                              for k, v in vars(args).items()}, "rows": []}

    def add(self, row: dict) -> None:
        self.data["rows"].append(row)
        self.path.write_text(json.dumps(self.data, indent=2) + "\n")
        print(json.dumps(row), flush=True)


def _within(deadline: float | None) -> bool:
    return deadline is None or time.time() < deadline


def _block(tree):
    return jax.block_until_ready(tree)


def _timed(fn, *args):
    started = time.perf_counter()
    out = _block(fn(*args))
    return out, time.perf_counter() - started


def _bytes(tree) -> int:
    return int(sum(x.size * x.dtype.itemsize for x in jax.tree.leaves(tree)))


def _built(cfg: settings.ProgramConfig, built: trainer.Trainer | None = None):
    """``(trainer, sharding, params, like, seconds)``: what the programs of ``cfg`` are lowered
    with, built as ``ctjax.run`` builds them (:func:`ctjax.programs.build`) but outside its
    cache, and the time that took."""
    started = time.perf_counter()
    built = built or trainer.make_trainer(cfg)
    _, sharding, params, like = programs.build(built, cfg)
    return built, sharding, params, like, time.perf_counter() - started


def _program_keys(cfg: settings.ProgramConfig, chunk: int) -> set:
    return {("init", None), ("warmup", cfg.train.warmup), ("learn", chunk), ("evaluate", None)}


class Timeline:
    """Per program of a ``programs.Compiling``, how long fetching it waited and when it
    returned (seconds from the start): where a run's compile wait goes."""

    def __init__(self, compiling: programs.Compiling):
        self.compiling, self.started, self.events = compiling, time.perf_counter(), {}

    def get(self, key, running=None):
        before = time.perf_counter()
        program = self.compiling.get(key, running)
        after = time.perf_counter()
        name = key[0] if key[1] is None else f"{key[0]}_{key[1]}"
        self.events[name] = {"waited_s": round(after - before, 2),
                             "fetched_at_s": round(after - self.started, 2)}
        return program


def measure(cfg: settings.ProgramConfig, chunk: int, built: trainer.Trainer | None = None,
            full_eval: bool = False, overlap: bool = True) -> dict:
    """Compiles the run's programs for ``cfg`` and runs the init, the warm-up, one learning
    chunk of ``chunk`` steps and one evaluation as ``ctjax.run`` does: each as soon as its
    program is compiled, so that the warm-up runs while the learning program compiles and the
    evaluation compiles while the chunk runs (``compile_wait_s`` counts what the chunk did not
    hide; a run would have the second chunk hide the rest of the evaluation's compile, which
    this one-chunk measure leaves counted, see the evaluation's ``waited_s``). With
    ``overlap=False`` nothing runs before every program is compiled.

    The evaluation of a fresh policy ends early (hopper falls within ~20 steps); with
    ``full_eval`` an evaluation whose episodes never terminate is timed too: the cost of
    evaluating a policy that survives the whole time limit."""
    built, sharding, params, like, build_s = _built(cfg, built)
    m = params.seed.shape[0]
    keys = _program_keys(cfg, chunk)
    started = time.perf_counter()
    compiling = programs.Compiling(built, keys, like, params, sharding, {})
    timeline = Timeline(compiling)
    if not overlap:
        compiling.wait_all()
    state, init_s = _timed(timeline.get(("init", None)), params)
    warmup = timeline.get(("warmup", cfg.train.warmup))
    (state, _), warmup_s = _timed(warmup, state, params)
    learn = timeline.get(("learn", chunk))
    startup_s = time.perf_counter() - started  # until the first learning step can start
    (state, metrics), learn_s = _timed(learn, state, params)
    evaluate = timeline.get(("evaluate", None))  # compiled beside the chunk, as in a run
    evaluation, eval_s = _timed(evaluate, state.agent, state.eval_key)
    early_eval = cfg.eval.every / chunk * learn_s + eval_s  # one eval.every span of the run
    full = {}
    if full_eval:
        env, eval_env = trainer.make_envs(cfg)
        never_ending = trainer.make_trainer(cfg, env, _never_ending(eval_env))
        program = programs.lowered_program(never_ending, ("evaluate", None), like, params,
                                           sharding).compile()
        _, full["eval_full_length_s"] = _timed(program, state.agent, state.eval_key)
        per_eval = cfg.eval.every / chunk * learn_s + full["eval_full_length_s"]
        full["member_steps_per_s_full_eval"] = round(m * cfg.eval.every / per_eval, 1)
    temp = {f"{phase}_temp_bytes":
            int(compiling.ready[phase, length].memory_analysis().temp_size_in_bytes)
            for phase, length in keys if phase != "init"}
    stats = jax.devices()[0].memory_stats() or {}
    return {
        "env": cfg.env, "impl": physics.resolve(cfg.physics.impl, cfg.env, members=m),
        "algo": cfg.algo, "members": m, "devices": sharding.mesh.size,
        "chunk": chunk, "eval_every": cfg.eval.every, "eval_episodes": cfg.eval.episodes,
        "solver": [cfg.physics.iterations, cfg.physics.ls_iterations],
        "build_s": round(build_s, 2), "init_s": round(init_s, 3),
        "overlap": overlap, "compile_s": round(compiling.compile_s, 2),
        "compile_wait_s": round(compiling.waited_s, 2), "startup_s": round(startup_s, 2),
        "programs": timeline.events,
        "warmup_member_steps_per_s": round(m * cfg.train.warmup / warmup_s, 1),
        "learn_ms_per_step": round(1e3 * learn_s / chunk, 3),
        "eval_s": round(eval_s, 3),
        "member_steps_per_s_learning": round(m * chunk / learn_s, 1),
        "member_steps_per_s_early_eval": round(m * cfg.eval.every / early_eval, 1),
        **full,
        "state_bytes_per_member": _bytes(state) // m,
        **temp,
        "peak_bytes_in_use": stats.get("peak_bytes_in_use"),
        "eval_return_mean": float(np.mean(np.asarray(evaluation["eval_returns"]))),
        "overflow_steps": int(np.sum(np.asarray(metrics["overflow"])))
        + int(np.sum(np.asarray(evaluation["eval_overflow"]))),
        "critic_loss": float(np.mean(np.asarray(metrics["critic_loss"]))),
    }


def _cfg(args, env: str, algo: str, members: int, *extra: str) -> settings.ProgramConfig:
    return config.parse([f"env={env}", f"algo={algo}", f"seeds={members}",
                         f"steps={args.steps}", f"train.warmup={args.warmup}",
                         f"devices={args.devices}", "out=unused", *extra]).program


def throughput(args) -> None:
    """Per env and member count: compile, start-up, learning and evaluation speed of a run's
    programs (:func:`measure`)."""
    results = Results(args.out, args.name or f"throughput-{args.env}-{args.algo}", args)
    full_eval = {int(m) for m in args.full_eval.split(",") if m}
    for env in args.env.split(","):
        for members in [int(m) for m in args.members.split(",")]:
            if not _within(args.deadline):
                print(f"deadline reached; skipped {env} x {members}")
                continue
            cfg = _cfg(args, env, args.algo, members, *args.set)
            results.add(measure(cfg, args.chunk or cfg.eval.every,
                                full_eval=members in full_eval, overlap=not args.no_overlap))


def compile_times(args) -> None:
    """Each program lowered and compiled alone, one after another in
    ``programs.LOWERING_ORDER``: where a run's compile goes. Later programs reuse XLA's
    in-process GEMM autotuning results of earlier ones, so only the first program's compile is
    cold."""
    results = Results(args.out, args.name or f"compile-{args.env}-{args.algo}", args)
    for members in [int(m) for m in args.members.split(",")]:
        cfg = _cfg(args, args.env, args.algo, members, *args.set)
        built, sharding, params, like, build_s = _built(cfg)
        for key in programs.in_lowering_order(_program_keys(cfg, args.chunk or cfg.eval.every)):
            started = time.perf_counter()
            lowered = programs.lowered_program(built, key, like, params, sharding)
            lower_s = time.perf_counter() - started
            started = time.perf_counter()
            lowered.compile()
            results.add({"env": cfg.env, "algo": cfg.algo, "members": members,
                         "build_s": round(build_s, 2), "program": key[0],
                         "lower_s": round(lower_s, 2),
                         "compile_s": round(time.perf_counter() - started, 2)})


def stages(args) -> None:
    """The learning chunk with one stage at a time replaced by a no-op; eval timed apart."""
    results = Results(args.out, args.name or f"stages-{args.env}-{args.algo}", args)
    cfg = _cfg(args, args.env, args.algo, args.members, *args.set)
    env, eval_env = trainer.make_envs(cfg)  # Warp's contact room sized as a run sizes it
    for stage in args.stages.split(","):
        if not _within(args.deadline):
            print(f"deadline reached; skipped {stage}")
            continue
        variant_cfg, built = STAGES[stage](cfg, env, eval_env)
        row = measure(variant_cfg, args.chunk or 1000, built)
        results.add({"without": stage, **row})


def _segment(members: int, variants: int, step: int, rng: np.random.Generator) -> dict:
    """A learning segment's progress event as the runner sends it: a train row and an eval
    row per member, of ``variants`` variants."""
    who = [{"member": m, "seed": m // variants, "variant": f"v{m % variants}"}
           for m in range(members)]
    train = [{**w, "step": step, "phase": "learn", "diverged": False,
              **{c: float(rng.normal()) for c in logs.NUMERIC_TRAIN_COLUMNS}} for w in who]
    evals = [{**w, "step": step, "return_mean": float(rng.normal()), "return_std": 1.0}
             for w in who]
    return {"event": "segment", "phase": "learn", "length": 5000, "members": members,
            "seconds": 20.0, "train_rows": train, "eval_rows": evals}


def tracking_cost(args) -> None:
    """Host time per learning segment that each tracker adds (``log.tensorboard``,
    ``log.wandb`` under ``WANDB_MODE=offline``): the progress listener fed the runner's rows,
    which are on the host already, so that it never waits on the device."""
    import tempfile

    from ctjax import tracking

    results = Results(args.out, args.name or "tracking", args)
    os.environ.setdefault("WANDB_MODE", "offline")
    os.environ.setdefault("WANDB_SILENT", "true")
    makers = {"tensorboard": lambda d: tracking.TensorBoard(d / "tensorboard"),
              "wandb": lambda d: tracking.WandB("ctjax-bench", d, {})}
    rng = np.random.default_rng(0)
    for members in [int(m) for m in args.members.split(",")]:
        events = [_segment(members, args.variants, 5000 * (i + 1), rng)
                  for i in range(args.segments)]
        for name in args.trackers.split(","):
            with tempfile.TemporaryDirectory() as directory:
                listen = tracking.listener([makers[name](Path(directory))])
                started = time.perf_counter()
                for event in events:
                    listen(event["length"], event)
                segments_s = time.perf_counter() - started
                listen(0, {"event": "end"})
            results.add({"tracker": name, "members": members, "variants": args.variants,
                         "segments": args.segments,
                         "ms_per_segment": round(1000 * segments_s / args.segments, 2)})


def _frozen_env(env: interface.Env) -> interface.Env:
    """An env whose step returns the current state and a fixed output: no physics."""
    def step(state, action, key):
        del key
        out = interface.StepOutput(next_obs=state.obs + 0 * jnp.sum(action), reward=jnp.zeros(()),
                              terminated=jnp.array(False), truncated=jnp.array(False),
                              finite=jnp.array(True), episode_return=jnp.zeros(()))
        return state, out
    return env._replace(step=step)


def _never_ending(env: interface.Env) -> interface.Env:
    """An env whose episodes end only at the time limit (nothing terminates)."""
    def advance(state, action):
        state, out = env.advance(state, action)
        return state, out.replace(terminated=jnp.array(False),
                                  truncated=state.t >= env.episode_length)
    return env._replace(advance=advance)


def _idle_agent(cfg: settings.ProgramConfig, env: interface.Env):
    agent = trainer.make_agent(cfg, env.obs_size, env.action_size)
    idle = lambda state, batch, key: (state, {"critic_loss": jnp.sum(batch.reward) * 0})
    return agent._replace(update_critic=idle, update_actor=lambda s, b, k: (s, {}))


def _first_slots(buffer, key, batch_size, random_pairs=False):
    del key, random_pairs
    first = jax.tree.map(lambda column: column[:batch_size], buffer.data)
    second = jax.tree.map(lambda column: column[1:batch_size + 1], buffer.data)
    return first, second, buffer.ended[:batch_size]


def _without_ct(cfg: settings.ProgramConfig) -> settings.ProgramConfig:
    """``cfg`` with every variant's c.t. off: no discriminator, no temperature, no mixing."""
    plain = tuple(dataclasses.replace(v, algo=v.learner) for v in cfg.variants)
    return dataclasses.replace(cfg, algo=cfg.learner, variants=plain)


def _mixer_drawing_beta_with_jax(cfg: settings.ProgramConfig, env: interface.Env):
    draw = lambda key, beta, shape: jax.random.beta(key, beta, beta, shape)
    return transitions.make_mixer(env.obs_size, env.action_size, cfg.train.hidden,
                                  cfg.ct.disc_lr, cfg.ct.beta_lr, cfg.ct.beta_min, draw)


# stage: (cfg, env, eval_env) -> (the config measured, its trainer without that stage)
STAGES = {
    "nothing": lambda cfg, env, eval_env: (cfg, trainer.make_trainer(cfg, env, eval_env)),
    "env_step": lambda cfg, env, eval_env: (
        cfg, trainer.make_trainer(cfg, _frozen_env(env), eval_env)),
    "env_reset": lambda cfg, env, eval_env: (cfg, trainer.make_trainer(cfg, env._replace(
        step=lambda state, action, key: env.advance(state, action)), eval_env)),
    "buffer_add": lambda cfg, env, eval_env: (cfg, trainer.make_trainer(
        cfg, env, eval_env, replay=replay.Replay(add=lambda buffer, *a: buffer))),
    "pair_sampling": lambda cfg, env, eval_env: (cfg, trainer.make_trainer(
        cfg, env, eval_env, replay=replay.Replay(sample_pairs=_first_slots))),
    "mixing_discriminator_beta": lambda cfg, env, eval_env: (
        _without_ct(cfg), trainer.make_trainer(_without_ct(cfg), env, eval_env)),
    "loop_free_beta_draw": lambda cfg, env, eval_env: (cfg, trainer.make_trainer(
        cfg, env, eval_env, mixer=_mixer_drawing_beta_with_jax(cfg, env))),
    "agent_updates": lambda cfg, env, eval_env: (cfg, trainer.make_trainer(
        cfg, env, eval_env, agent=_idle_agent(cfg, env))),
}


def brax_sac(args) -> None:
    """Brax's own SAC on the same env and solver: num_envs=1, batch 256, one update per step."""
    from brax.training.agents.sac import train as brax_train

    if not _within(args.deadline):
        print("deadline reached; skipped Brax SAC")
        return
    if not hasattr(jax, "device_put_replicated"):
        raise SystemExit(f"bench brax: Brax's SAC calls jax.device_put_replicated, which jax "
                         f"{jax.__version__} no longer has; allowed: an older jax that has it")
    results = Results(args.out, f"brax-sac-{args.env}", args)
    cfg = _cfg(args, args.env, "sac", 1, *args.set)
    env = brax_mjx.brax_environment(cfg.env, cfg.physics.iterations, cfg.physics.ls_iterations)
    seen = []
    started = time.perf_counter()
    epoch_steps = args.chunk or 1000
    brax_train.train(environment=env, num_timesteps=args.warmup + 2 * epoch_steps,
                     episode_length=1000, num_envs=1, batch_size=256, grad_updates_per_step=1,
                     min_replay_size=args.warmup, max_replay_size=args.steps,
                     learning_rate=3e-4, discounting=0.99, num_evals=3, num_eval_envs=16,
                     seed=0, progress_fn=lambda step, metrics: seen.append(
                         (step, float(metrics.get("training/sps", np.nan)))))
    total_s = time.perf_counter() - started
    epochs = [sps for step, sps in seen if step > 0]  # the first epoch includes its compile
    results.add({"env": cfg.env, "solver": [cfg.physics.iterations, cfg.physics.ls_iterations],
                 "num_envs": 1, "batch_size": 256, "epoch_steps": epoch_steps,
                 "env_steps_per_s_first_epoch": epochs[0], "env_steps_per_s": epochs[-1],
                 "total_s": round(total_s, 1)})


def solver_setting(text: str, env: str) -> tuple[int, int]:
    """``(iterations, ls_iterations)`` of a setting written ``ITERxLS``, or ``xml``: the
    model's own."""
    if text != "xml":
        iterations, ls = text.split("x")
        return int(iterations), int(ls)
    if env.startswith(tasks.GYM_PREFIX):
        from ctjax.tasks import gym as gym_tasks

        return gym_tasks.solver_defaults(env[len(tasks.GYM_PREFIX):])
    from brax import envs as brax_envs

    options = brax_envs.get_environment(brax_mjx.BRAX_NAMES[env], backend="mjx").sys.opt
    return int(options.iterations), int(options.ls_iterations)


def solver(args) -> None:
    """Per env and solver setting: ms per step of 256 envs, non-finite rate and the mean reward
    of a random policy over 256 envs x 1000 steps (same actions and resets for every setting)."""
    results = Results(args.out, "solver", args)
    for name in args.env.split(","):
        for setting in args.settings.split(","):
            if not _within(args.deadline):
                print(f"deadline reached; skipped {name} {setting}")
                continue
            iterations, ls = solver_setting(setting, name)
            env = tasks.make_env(name, iterations, ls)
            rollout = jax.jit(partial(_random_rollout, env, args.envs, args.rollout))
            started = time.perf_counter()
            compiled = rollout.lower(jax.random.PRNGKey(0)).compile()
            compile_s = time.perf_counter() - started
            out, seconds = _timed(compiled, jax.random.PRNGKey(0))
            out = jax.device_get(out)
            results.add({"env": name, "setting": setting, "iterations": iterations,
                         "ls_iterations": ls, "envs": args.envs, "steps": args.rollout,
                         "compile_s": round(compile_s, 2),
                         "ms_per_step": round(1e3 * seconds / args.rollout, 3),
                         "nonfinite_rate": float(out["nonfinite"]) / (args.envs * args.rollout),
                         "mean_reward": float(out["reward"]),
                         "episodes": int(out["episodes"]),
                         **_against_gymnasium(name, iterations, ls)})


def _against_gymnasium(name: str, iterations: int, ls: int) -> dict:
    """For a Gymnasium-family task: the one-step errors against Gymnasium at this setting."""
    if not name.startswith(tasks.GYM_PREFIX):
        return {}
    from ctjax.tasks import gym_check

    errors = gym_check.one_step_errors(name[len(tasks.GYM_PREFIX):], 1000, 0, iterations, ls)
    return {"one_step_states": 1000, **gym_check.summary(errors)}


def _random_rollout(env: interface.Env, count: int, steps: int, key: jax.Array) -> dict:
    reset_key, run_key = jax.random.split(key)
    states = jax.vmap(env.reset)(jax.random.split(reset_key, count))

    def step(states, key):
        action_key, reset_key = jax.random.split(key)
        actions = jax.random.uniform(action_key, (count, env.action_size), minval=-1, maxval=1)
        states, out = jax.vmap(env.step)(states, actions, jax.random.split(reset_key, count))
        return states, (out.reward, out.ended)

    states, (rewards, ended) = jax.lax.scan(step, states, jax.random.split(run_key, steps))
    return {"reward": jnp.mean(rewards), "nonfinite": jnp.sum(states.nonfinite),
            "episodes": jnp.sum(ended)}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    tools = parser.add_subparsers(dest="tool", required=True)
    common = argparse.ArgumentParser(add_help=False)
    common.add_argument("--env", default="hopper")
    common.add_argument("--deadline", type=float, default=None)
    common.add_argument("--name", default=None)
    common.add_argument("--out", type=Path, default=Path("bench-results"))
    program = argparse.ArgumentParser(add_help=False, parents=[common])
    program.add_argument("--algo", default="sac_ct")
    program.add_argument("--steps", type=int, default=200_000, help="the run length whose "
                         "settings are measured (the buffer holds min(buffer_size, steps))")
    program.add_argument("--warmup", type=int, default=1000)
    program.add_argument("--chunk", type=int, default=None, help="env steps of learning timed "
                         "(throughput, compile: the run's eval.every, beside which the "
                         "evaluation compiles; stages, brax: 1000)")
    program.add_argument("--devices", type=int, default=0)
    program.add_argument("--set", nargs="*", action="extend", default=[], metavar="KEY=VALUE",
                         help="config overrides, as on the training command line "
                         "(e.g. physics.impl=warp physics.iterations=2); repeated --set add up")
    throughput_tool = tools.add_parser("throughput", parents=[program], help=throughput.__doc__)
    throughput_tool.add_argument("--members", default="16")
    throughput_tool.add_argument("--full-eval", default="16", help="member counts at which a "
                                 "full-length evaluation is timed too")
    throughput_tool.add_argument("--no-overlap", action="store_true", help="compile every "
                                 "program before running any")
    compile_tool = tools.add_parser("compile", parents=[program], help=compile_times.__doc__)
    compile_tool.add_argument("--members", default="16")
    stages_tool = tools.add_parser("stages", parents=[program], help=stages.__doc__)
    stages_tool.add_argument("--members", type=int, default=16)
    stages_tool.add_argument("--stages", default=",".join(STAGES), help="the variants, by "
                             "name: " + ", ".join(STAGES))
    tools.add_parser("brax", parents=[program], help=brax_sac.__doc__)
    tracking_tool = tools.add_parser("tracking", parents=[common], help=tracking_cost.__doc__)
    tracking_tool.add_argument("--members", default="20,90")
    tracking_tool.add_argument("--variants", type=int, default=9)
    tracking_tool.add_argument("--segments", type=int, default=40)
    tracking_tool.add_argument("--trackers", default="tensorboard,wandb")
    solver_tool = tools.add_parser("solver", parents=[common], help=solver.__doc__)
    solver_tool.add_argument("--settings", default="1x4,2x6,xml")
    solver_tool.add_argument("--envs", type=int, default=256)
    solver_tool.add_argument("--rollout", type=int, default=1000)
    args = parser.parse_args()
    if args.tool == "stages":
        unknown = sorted(set(args.stages.split(",")) - set(STAGES))
        if unknown:
            parser.error(f"--stages: unknown {', '.join(unknown)}; allowed: {', '.join(STAGES)}")
    {"throughput": throughput, "stages": stages, "brax": brax_sac, "solver": solver,
     "compile": compile_times, "tracking": tracking_cost}[args.tool](args)


if __name__ == "__main__":
    main()
