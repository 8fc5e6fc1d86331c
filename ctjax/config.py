"""Typed run configuration: parsed from ``key=value`` overrides, validated and resolved once.

A run is described by one frozen :class:`Config`: its ``program`` (what shapes the compiled
programs) and its ``run`` (what only the run uses). :func:`parse` turns command-line overrides
(``env=ant algo=sac_ct ct.tolerance=0.05 seeds=8 sweep.ct.tolerance=[0.05,0.1]``) into it, and
every problem is raised as :class:`ConfigError`, whose one-line message names the key, the bad
value and what is allowed. Nothing is mutated after :func:`parse` returns.

The members' variants are resolved here too: ``sweep.KEY=[...]`` lists make their Cartesian
product, and ``variants=[...]`` lists them one by one, each written as its label, e.g.
``variants=[sac,sac_ct,sac_ct[ct.tolerance=0.05],sac_ct[ct.tune_beta=false,ct.beta=0.3]]``.
Either way ``Program.variants`` holds the labels, ``algo[key=value ...]``.
"""

from __future__ import annotations

import dataclasses
import difflib
import itertools
import json
import time
import typing
from dataclasses import dataclass, field
from pathlib import Path

from ctjax.errors import ConfigError
from ctjax.tasks.solver import IMPLS, SOLVER_DEFAULTS

ENV_ALIASES = {"hopper": "hopper", "walker": "walker", "walker2d": "walker", "ant": "ant",
               "cheetah": "cheetah", "halfcheetah": "cheetah"}
# The Gymnasium family (ctjax/tasks/gym.py): gym/hopper, gym/walker2d, ...
ENV_ALIASES.update({f"gym/{alias}": f"gym/{name}" for alias, name in ENV_ALIASES.items()})


def env_file_name(env: str) -> str:
    """A task's name as it appears in file and directory names (gym/hopper: gym-hopper)."""
    return env.replace("/", "-")


# algo -> (learner, continuous transitions on)
ALGOS = {"sac": ("sac", False), "sac_ct": ("sac", True), "td3": ("td3", False),
         "td3_ct": ("td3", True)}
CHOICES = {"env": tuple(ENV_ALIASES), "algo": tuple(ALGOS), "physics.impl": IMPLS,
           "train.updates": ("per_step", "per_episode"),
           "ct.pairs": ("consecutive", "random"), "ct.ratio": ("beta", "uniform")}
# Keys whose values may differ between members of one compiled program: they are array leaves
# of the members' params, not shapes or code.
SWEEPABLE = ("algo", "ct.tolerance", "ct.beta", "ct.tune_beta", "ct.pairs", "ct.ratio")


def option(default, help: str):
    """A config field with its ``--help`` text."""
    if isinstance(default, type):
        return field(default_factory=default, metadata={"help": help})
    return field(default=default, metadata={"help": help})


@dataclass(frozen=True)
class PhysicsConfig:
    impl: str = option("auto", "MJX's physics: warp (MuJoCo Warp) on a CUDA GPU with warp-lang, "
                       "else jax; config.json records the one used")
    iterations: int | None = option(None, "MJX solver iterations; none: the env's default "
                                    "(ctjax/tasks/solver.py)")
    ls_iterations: int | None = option(None, "MJX line-search iterations; none: the env's "
                                       "default")
    episode_length: int = option(1000, "time limit in env steps (a truncation)")


@dataclass(frozen=True)
class TrainConfig:
    batch_size: int = option(256, "transitions per gradient step")
    buffer_size: int = option(1_000_000, "replay capacity; the buffer holds min(this, steps)")
    warmup: int = option(5000, "env steps of uniformly random actions before the first update")
    updates: str = option("per_step", "per_step: one update after each env step; "
                          "per_episode: an episode of L steps is followed by L updates")
    gamma: float = option(0.99, "discount")
    tau: float = option(0.005, "polyak step of the target networks, every critic step")
    hidden_size: int = option(256, "units per hidden layer of every MLP")
    hidden_layers: int = option(2, "hidden layers of every MLP")

    @property
    def hidden(self) -> tuple[int, ...]:
        """The widths of every MLP's hidden layers."""
        return (self.hidden_size,) * self.hidden_layers


@dataclass(frozen=True)
class SACConfig:
    lr: float = option(3e-4, "Adam learning rate of actor, critics and alpha")
    init_alpha: float = option(1.0, "initial entropy temperature (tuned toward -|A|)")


@dataclass(frozen=True)
class TD3Config:
    lr: float = option(1e-3, "Adam learning rate of actor and critics")
    policy_delay: int = option(2, "critic steps per actor step")
    target_noise: float = option(0.2, "std of the target policy's smoothing noise")
    noise_clip: float = option(0.5, "clip of that noise")
    explore_noise: float = option(0.1, "std of the exploration noise")


@dataclass(frozen=True)
class CTConfig:
    tolerance: float = option(0.1, "m of Eq. 5")
    beta: float = option(1.0, "initial beta when tuned, the fixed beta with tune_beta=false")
    tune_beta: bool = option(True, "tune beta by Eqs. 4-5")
    beta_min: float = option(1e-3, "beta is clipped to [beta_min, 1]")
    beta_lr: float = option(3e-4, "Adam learning rate of log beta")
    disc_lr: float = option(3e-4, "Adam learning rate of the discriminator (Eq. 2)")
    pairs: str = option("consecutive", "random: the paper's (R) ablation")
    ratio: str = option("beta", "uniform: the paper's (U) ablation, eps ~ U[0, 1]")


@dataclass(frozen=True)
class EvalConfig:
    every: int = option(5000, "evaluate at every multiple of this, counted from step 0, "
                        "after the warm-up")
    episodes: int = option(10, "deterministic episodes per evaluation")
    final_window: int = option(1, "the run ends with this many evaluations (the paper's "
                               "score: 5) ...")
    final_every: int = option(1000, "... this many steps apart")


@dataclass(frozen=True)
class CheckpointConfig:
    every: int = option(50_000, "env steps between checkpoints (at the next chunk end)")
    every_s: float = option(600.0, "and seconds between checkpoints")
    keep: int = option(2, "checkpoints kept")


@dataclass(frozen=True)
class Program:
    """What the compiled programs depend on: a run with the same Program reuses them."""

    env: str = option("hopper", "the task: Brax's MJX port, or gym/NAME for Gymnasium's v4 "
                      "task on MJX; walker2d and halfcheetah name walker and cheetah")
    algo: str = option("sac_ct", "the learner, and _ct for continuous transitions")
    seeds: int = option(1, "members per variant")
    steps: int = option(200_000, "env steps per member, warm-up included")
    devices: int = option(0, "devices the members are sharded over; 0: all")
    physics: PhysicsConfig = option(PhysicsConfig, "")
    train: TrainConfig = option(TrainConfig, "")
    sac: SACConfig = option(SACConfig, "")
    td3: TD3Config = option(TD3Config, "")
    ct: CTConfig = option(CTConfig, "")
    eval: EvalConfig = option(EvalConfig, "")
    variants: tuple[str, ...] = ()  # labels, resolved by parse() from sweep.* or variants=

    @property
    def learner(self) -> str:
        return ALGOS[self.algo][0]


@dataclass(frozen=True)
class RunSettings:
    """What only the run uses: where it writes, its seeds, when it checkpoints and stops."""

    seed: int = option(0, "members of a variant use seeds seed, seed+1, ...")
    out: str | None = option(None, "run directory (new or empty); none: "
                             "runs/<env>-<algo>-<time> (a sweep: <env>-<N>-variants-<time>)")
    checkpoint: CheckpointConfig = option(CheckpointConfig, "")
    resume: str | None = option(None, "a run directory to continue from its newest checkpoint")
    stop_after: int | None = option(None, "checkpoint and stop at the first chunk end at or "
                                    "after this many env steps")
    time_limit: float | None = option(None, "checkpoint and stop at the first chunk end after "
                                      "this many seconds")


@dataclass(frozen=True)
class Config:
    """A resolved run: ``program`` (what is compiled) and ``run`` (what only the run uses).
    Command-line keys name the fields of either without a prefix: ``env=ant``, ``seed=3``,
    ``ct.tolerance=0.05``, ``checkpoint.every=10000``."""

    program: Program = field(default_factory=Program)
    run: RunSettings = field(default_factory=RunSettings)

    @classmethod
    def parse(cls, argv: list[str]) -> "Config":
        """Builds a validated, resolved Config from ``key=value`` strings."""
        return parse(argv)


INVOCATION = ("resume", "stop_after", "time_limit")  # how one call runs; not saved


def _leaf_types(cls, prefix="") -> dict[str, type]:
    hints = typing.get_type_hints(cls)
    out = {}
    for f in dataclasses.fields(cls):
        hint = hints[f.name]
        if dataclasses.is_dataclass(hint):
            out.update(_leaf_types(hint, f"{prefix}{f.name}."))
        elif f.name != "variants":
            out[f"{prefix}{f.name}"] = hint
    return out


PROGRAM_LEAVES = _leaf_types(Program)
RUN_LEAVES = _leaf_types(RunSettings)
LEAVES = {**PROGRAM_LEAVES, **RUN_LEAVES}


def _base_type(hint) -> tuple[type, bool]:
    """``(int, True)`` for ``int | None``; ``(float, False)`` for ``float``."""
    args = [a for a in typing.get_args(hint) if a is not type(None)]
    return (args[0], True) if args else (hint, False)


def _type_name(hint) -> str:
    base, optional = _base_type(hint)
    name = {int: "an integer", float: "a number", bool: "true or false", str: "a string"}[base]
    return name + (" or none" if optional else "")


def parse_value(key: str, text: str):
    """Converts the text of one override to the type that ``key`` holds."""
    hint = LEAVES[key]
    base, optional = _base_type(hint)
    value = text.strip()
    if optional and value.lower() in ("none", "null"):
        return None
    try:
        if base is bool:
            lowered = value.lower()
            if lowered not in ("true", "false", "1", "0", "yes", "no"):
                raise ValueError
            parsed = lowered in ("true", "1", "yes")
        elif base is int:
            number = float(value.replace("_", ""))
            if not number.is_integer():
                raise ValueError
            parsed = int(number)
        elif base is float:
            parsed = float(value)
        else:
            parsed = value
    except ValueError:
        raise ConfigError(f"{key}={text!r} is not {_type_name(hint)}") from None
    if key in CHOICES and parsed not in CHOICES[key]:
        raise ConfigError(f"{key}={text!r} is not allowed; allowed: {', '.join(CHOICES[key])}")
    return parsed


def _split_top(text: str, separators: str) -> list[str]:
    """``text`` split at ``separators`` outside square brackets; empty items dropped."""
    items, depth, current = [], 0, ""
    for char in text:
        depth += (char == "[") - (char == "]")
        if char in separators and depth == 0:
            items.append(current)
            current = ""
        else:
            current += char
    return [item.strip() for item in [*items, current] if item.strip()]


def _list_items(key: str, text: str) -> list[str]:
    inner = text.strip()
    if not (inner.startswith("[") and inner.endswith("]")) or not inner[1:-1].strip():
        raise ConfigError(f"{key}={text!r} is not a list; write e.g. {key}=[a,b]")
    return _split_top(inner[1:-1], ",")


def _format(value) -> str:
    return str(value).lower() if isinstance(value, bool) else str(value)


def variant_label(algo: str, settings: dict) -> str:
    """``sac_ct[ct.tolerance=0.05 ct.beta=0.3]``, or the algo alone without settings."""
    tags = " ".join(f"{key}={_format(value)}" for key, value in settings.items())
    return f"{algo}[{tags}]" if tags else algo


def parse_variant(text: str) -> tuple[str, dict]:
    """``(algo, {key: value})`` of a variant label such as ``sac_ct[ct.pairs=random]``; the
    settings inside the brackets are separated by spaces or commas."""
    algo, bracket, rest = text.strip().partition("[")
    if bracket and not rest.endswith("]"):
        raise ConfigError(f"variant {text!r} is not algo[key=value ...]; e.g. "
                          "sac_ct[ct.tolerance=0.05]")
    algo = parse_value("algo", algo.strip())
    settings = {}
    for item in _split_top(rest[:-1], ", ") if bracket else []:
        key, sep, value = item.partition("=")
        if not sep or key not in SWEEPABLE or key == "algo":
            raise ConfigError(f"variant {text!r}: {item!r} is not allowed; allowed: "
                              + ", ".join(f"{k}=..." for k in SWEEPABLE if k != "algo"))
        settings[key] = parse_value(key, value)
    return algo, settings


def _resolve_variants(values: dict, sweep: dict, listed: list[str] | None) -> tuple[str, ...]:
    if listed is not None and sweep:
        raise ConfigError("variants= and sweep.* cannot be combined; allowed: one of them")
    if listed is not None:
        labels = [variant_label(*parse_variant(item)) for item in listed]
        duplicated = sorted({label for label in labels if labels.count(label) > 1})
        if duplicated:
            raise ConfigError(f"variants= lists {duplicated[0]} twice; allowed: each once")
        return tuple(labels)
    labels = []
    for combo in itertools.product(*sweep.values()):
        chosen = dict(zip(sweep, combo))
        algo = chosen.pop("algo", values.get("algo", Program.algo))
        labels.append(variant_label(algo, chosen))
    return tuple(labels)


def _build(cls, values: dict, prefix=""):
    hints = typing.get_type_hints(cls)
    kwargs = {}
    for f in dataclasses.fields(cls):
        key = f"{prefix}{f.name}"
        if dataclasses.is_dataclass(hints[f.name]):
            kwargs[f.name] = _build(hints[f.name], values, key + ".")
        elif key in values:
            kwargs[f.name] = values[key]
    return cls(**kwargs)


# Named sets of settings, given as protocol=NAME; keys given beside it win.
PRESETS = {
    # The authors' code (junfanlin/continuous-transition, a fork of Tianshou 0.2.5): no random
    # warm-up (the first updates follow the policy's first episode, with batches drawn with
    # replacement from what the buffer holds), updates in bursts at episode ends, as many as
    # the episode had steps, and 3 hidden layers.
    "authors": ("train.warmup=0", "train.updates=per_episode", "train.hidden_layers=3"),
}

RESUMABLE = ("steps", "devices", "physics.impl", *INVOCATION)  # keys that resume= may give


def parse(argv: list[str]) -> Config:
    """Builds a validated, resolved Config from ``key=value`` strings. With ``resume=DIR`` the
    run's saved ``config.json`` is the base and only ``RESUMABLE`` keys may be given."""
    keys = [arg.partition("=")[0] for arg in argv]
    twice = next((key for key in keys if keys.count(key) > 1), None)
    if twice is not None:
        given = ", ".join(arg for arg in argv if arg.partition("=")[0] == twice)
        raise ConfigError(f"{twice} is given more than once ({given}); allowed: each key once")
    resume = [arg.partition("=")[2] for arg in argv if arg.partition("=")[0] == "resume"]
    return _resumed(Path(resume[0]), argv) if resume else _parse(argv)


def _with_presets(argv: list[str]) -> list[str]:
    """``argv`` with each ``protocol=NAME`` replaced by its preset's settings, put first so
    that the keys given beside it win."""
    presets, rest = [], []
    for arg in argv:
        key, _, name = arg.partition("=")
        if key != "protocol":
            rest.append(arg)
        elif name in PRESETS:
            presets.extend(PRESETS[name])
        else:
            raise ConfigError(f"protocol={name!r} is not allowed; allowed: {', '.join(PRESETS)}")
    return presets + rest


def _parse(argv: list[str]) -> Config:
    values, sweep, listed = {}, {}, None
    for arg in _with_presets(argv):
        key, sep, text = arg.partition("=")
        if not sep or not key:
            raise ConfigError(f"{arg!r} is not key=value; e.g. env=hopper algo=sac_ct seeds=8")
        if key.startswith("sweep."):
            swept = key[len("sweep."):]
            if swept not in SWEEPABLE:
                raise ConfigError(f"{key} cannot be swept; allowed: "
                                  + ", ".join(f"sweep.{k}" for k in SWEEPABLE))
            sweep[swept] = tuple(parse_value(swept, item)
                                 for item in _list_items(key, text))
        elif key == "variants":
            listed = _list_items(key, text)
        elif key in LEAVES:
            values[key] = parse_value(key, text)
        else:
            raise ConfigError(unknown_key_message(key))
    variants = _resolve_variants(values, sweep, listed)
    values["algo"] = parse_variant(variants[0])[0]
    values["env"] = ENV_ALIASES[values.get("env", "hopper")]
    if values.get("out") is None:
        stamp = time.strftime("%Y%m%d-%H%M%S")
        env = env_file_name(values["env"])
        named = values["algo"] if len(variants) == 1 else f"{len(variants)}-variants"
        values["out"] = f"runs/{env}-{named}-{stamp}"
    default_iterations, default_ls = SOLVER_DEFAULTS[values["env"]]
    if values.get("physics.iterations") is None:
        values["physics.iterations"] = default_iterations
    if values.get("physics.ls_iterations") is None:
        values["physics.ls_iterations"] = default_ls
    program = dataclasses.replace(_build(Program, values), variants=variants)
    config = Config(program=program, run=_build(RunSettings, values))
    validate(config)
    return config


def as_override(key: str, value) -> str:
    """The ``key=value`` argument that gives ``value`` (as saved in ``config.json``)."""
    if value is None:
        return f"{key}=none"
    if isinstance(value, list):
        return f"{key}=[{','.join(str(v) for v in value)}]"
    return f"{key}={_format(value)}"


def _resumed(run_dir: Path, argv: list[str]) -> Config:
    saved_path = run_dir / "config.json"
    if not saved_path.is_file():
        raise ConfigError(f"resume={str(run_dir)!r} has no config.json; allowed: a ctjax run "
                          "directory")
    for arg in argv:
        key = arg.partition("=")[0]
        if key not in RESUMABLE:
            raise ConfigError(f"{key} cannot change on resume; allowed: {', '.join(RESUMABLE)}")
    saved = json.loads(saved_path.read_text())
    args = [as_override(k, v) for k, v in saved.items() if k != "out"] + [f"out={run_dir}"]
    cfg = _parse(args + argv)
    if cfg.program.steps < saved["steps"]:
        raise ConfigError(f"steps={cfg.program.steps} is below the run's steps="
                          f"{saved['steps']}; allowed: the same or more")
    if cfg.program.steps > saved["steps"]:  # the buffer keeps the capacity it was made with
        capacity = min(saved["train.buffer_size"], saved["steps"])
        cfg = _parse(args + argv + [f"train.buffer_size={capacity}"])
    return cfg


def unknown_key_message(key: str) -> str:
    """Names the nearest keys first (``lr`` -> ``sac.lr, td3.lr``), then where the rest are."""
    names = [*LEAVES, "variants"]
    tail = key.rsplit(".", 1)[-1]
    near = [k for k in names if k.rsplit(".", 1)[-1] == tail]
    near += [k for k in difflib.get_close_matches(key, names, n=3, cutoff=0.6) if k not in near]
    hint = f"did you mean {', '.join(near)}? " if near else ""
    return (f"unknown key {key!r}; {hint}python -m ctjax.train --help lists every key")


def _require(ok: bool, message: str):
    if not ok:
        raise ConfigError(message)


def validate(config: Config) -> None:
    """Raises ConfigError for the first setting that cannot make a run."""
    cfg, run = config.program, config.run
    for key in ("stop_after", "time_limit"):
        value = getattr(run, key)
        _require(value is None or value > 0, f"{key}={value} must be positive (or none)")
    positive = {"steps": cfg.steps, "seeds": cfg.seeds, "train.batch_size": cfg.train.batch_size,
                "train.buffer_size": cfg.train.buffer_size, "eval.every": cfg.eval.every,
                "eval.episodes": cfg.eval.episodes, "train.hidden_size": cfg.train.hidden_size,
                "train.hidden_layers": cfg.train.hidden_layers,
                "physics.episode_length": cfg.physics.episode_length,
                "td3.policy_delay": cfg.td3.policy_delay, "sac.lr": cfg.sac.lr,
                "td3.lr": cfg.td3.lr, "ct.beta_lr": cfg.ct.beta_lr, "ct.disc_lr": cfg.ct.disc_lr,
                "sac.init_alpha": cfg.sac.init_alpha, "checkpoint.every": run.checkpoint.every,
                "checkpoint.every_s": run.checkpoint.every_s,
                "checkpoint.keep": run.checkpoint.keep}
    for key, value in positive.items():
        _require(value > 0, f"{key}={value} must be positive")
    for key in ("physics.iterations", "physics.ls_iterations"):
        value = getattr(cfg.physics, key.split(".")[1])
        _require(value is None or value >= 1, f"{key}={value} must be at least 1 (or none)")
    _require(run.seed >= 0, f"seed={run.seed} must be non-negative")
    _require(cfg.devices >= 0, f"devices={cfg.devices} must be non-negative (0: all)")
    _require(0 <= cfg.train.gamma < 1, f"train.gamma={cfg.train.gamma} must be in [0, 1)")
    _require(0 < cfg.train.tau <= 1, f"train.tau={cfg.train.tau} must be in (0, 1]")
    _require(0 <= cfg.train.warmup < cfg.steps,
             f"train.warmup={cfg.train.warmup} must be in [0, steps={cfg.steps})")
    holds = min(cfg.train.warmup, cfg.train.buffer_size, cfg.steps)
    _require(cfg.train.updates == "per_episode" or cfg.train.batch_size <= holds,
             f"train.batch_size={cfg.train.batch_size} is larger than the {holds} transitions "
             f"the buffer holds when learning starts; allowed: train.batch_size <= {holds} "
             "(min of train.warmup, train.buffer_size)")
    _require(0 < cfg.ct.beta_min <= 1, f"ct.beta_min={cfg.ct.beta_min} must be in (0, 1]")
    for label in cfg.variants:
        ct = variant_ct(cfg, label)
        _require(ct.tolerance > 0, f"ct.tolerance={ct.tolerance} must be > 0")
        _require(0 < ct.beta <= 1, f"ct.beta={ct.beta} must be in (0, 1]")
        _require(ct.beta >= cfg.ct.beta_min,
                 f"ct.beta={ct.beta} is below ct.beta_min={cfg.ct.beta_min}; allowed: "
                 f"[{cfg.ct.beta_min}, 1]")
    algos = [parse_variant(label)[0] for label in cfg.variants]
    _require({ALGOS[algo][0] for algo in algos} == {cfg.learner},
             f"the variants' algos {sorted(set(algos))} mix learners; allowed: algos of one "
             "learner, e.g. sweep.algo=[sac,sac_ct]")
    final = cfg.eval.final_window, cfg.eval.final_every
    _require(final[0] >= 1 and final[1] >= 1,
             f"eval.final_window={final[0]} and eval.final_every={final[1]} must be positive")
    _require(cfg.steps - (final[0] - 1) * final[1] > cfg.train.warmup,
             f"eval.final_window={final[0]} x eval.final_every={final[1]} reaches back into the "
             f"warm-up (train.warmup={cfg.train.warmup}); allowed: a window after it")
    if cfg.learner == "td3" and cfg.train.updates == "per_step":
        delay = cfg.td3.policy_delay
        for phase, length, end in schedule(cfg):
            _require(phase == "warmup" or length % delay == 0,
                     f"the learning segment ending at step {end} is {length} steps, not a "
                     f"multiple of td3.policy_delay={delay}; allowed: train.warmup, eval.every "
                     "and eval.final_every that keep segments multiples of it")


def variant_ct(cfg: Program, label: str) -> CTConfig:
    """The c.t. settings of the variant ``label``: ``cfg.ct`` with the label's settings."""
    _, settings = parse_variant(label)
    return dataclasses.replace(cfg.ct, **{k.split(".")[1]: v for k, v in settings.items()})


def evaluation_steps(cfg: Program) -> list[int]:
    """The steps after which the members are evaluated: every multiple of ``eval.every``
    counted from step 0 that lies after the warm-up, and the run's final window of
    ``eval.final_window`` evaluations ``eval.final_every`` apart, ending at ``steps``."""
    every = range(cfg.eval.every * (cfg.train.warmup // cfg.eval.every + 1), cfg.steps + 1,
                  cfg.eval.every)
    final = (cfg.steps - i * cfg.eval.final_every for i in range(cfg.eval.final_window))
    return sorted({*every, *(step for step in final if step > cfg.train.warmup)})


def schedule(cfg: Program) -> list[tuple[str, int, int]]:
    """``(phase, env steps, step at its end)``: the warm-up, then learning segments that end at
    the evaluation steps (:func:`evaluation_steps`)."""
    done = cfg.train.warmup
    segments = [("warmup", done, done)] if done else []
    for end in evaluation_steps(cfg):
        segments.append(("learn", end - done, end))
        done = end
    return segments


def flatten(config: Config) -> dict:
    """The resolved config as saved in ``config.json``: ``{dotted.key: value}``, with
    ``variants`` as a list of labels and without the keys of one call (``INVOCATION``)."""
    program = {key: _get(config.program, key) for key in PROGRAM_LEAVES}
    run = {key: _get(config.run, key) for key in RUN_LEAVES if key not in INVOCATION}
    return {**program, "variants": list(config.program.variants), **run}


def changed(config: Config) -> dict:
    """The saved keys whose values differ from what the same env gets by default."""
    base = flatten(_parse([f"env={config.program.env}", f"out={config.run.out}"]))
    return {key: value for key, value in flatten(config).items() if base.get(key) != value}


def _get(cfg, dotted: str):
    for part in dotted.split("."):
        cfg = getattr(cfg, part)
    return cfg


def describe() -> list[tuple[str, str, str]]:
    """``(key, default, help)`` for every key, from the dataclasses' fields: ``--help``."""
    rows = []

    def walk(cls, prefix=""):
        hints = typing.get_type_hints(cls)
        for f in dataclasses.fields(cls):
            if dataclasses.is_dataclass(hints[f.name]):
                walk(hints[f.name], f"{prefix}{f.name}.")
            elif f.name != "variants":
                key = f"{prefix}{f.name}"
                default = f.default if f.default is not dataclasses.MISSING else None
                allowed = f" (one of {', '.join(CHOICES[key])})" if key in CHOICES else ""
                rows.append((key, _format(default).lower() if default is None else
                             _format(default), f.metadata.get("help", "") + allowed))

    walk(Program)
    walk(RunSettings)
    return rows
