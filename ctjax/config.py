"""Typed run configuration: parsed from ``key=value`` overrides, validated and resolved once.

A run is described by one frozen :class:`Config`: its ``program`` (what shapes the compiled
programs) and its ``run`` (what only the run uses), the settings of :mod:`ctjax.settings`.
:func:`parse` turns command-line overrides (``env=ant algo=sac_ct ct.tolerance=0.05 seeds=8
sweep.ct.tolerance=[0.05,0.1]``) into it, and every problem is raised as :class:`ConfigError`,
whose one-line message names the key, the bad value and what is allowed. Nothing is mutated
after :func:`parse` returns.

The members' variants are resolved here too: ``sweep.KEY=[...]`` lists make their Cartesian
product, and ``variants=[...]`` lists them one by one, each written as its label, e.g.
``variants=[sac,sac_ct,sac_ct[ct.tolerance=0.05],sac_ct[ct.tune_beta=false,ct.beta=0.3]]``.
Either way ``ProgramConfig.variants`` holds them as :class:`ctjax.settings.Variant`.
"""

from __future__ import annotations

import dataclasses
import itertools
import json
import time
from dataclasses import dataclass, field
from pathlib import Path

from ctjax.errors import ConfigError
from ctjax.overrides import (LEAVES, PROGRAM_LEAVES, RUN_LEAVES, as_override, format_value,
                             list_items, parse_value, parse_variant, unknown_key_message,
                             variant_label)
from ctjax.schedule import schedule
from ctjax.settings import (CHOICES, ENV_ALIASES, SWEEPABLE, ProgramConfig, RunConfig,
                            Variant, broken_rule, build, env_file_name, get)
from ctjax.tasks.solver import SOLVER_DEFAULTS


@dataclass(frozen=True)
class Config:
    """A resolved run: ``program`` (what is compiled) and ``run`` (what only the run uses).
    Command-line keys name the fields of either without a prefix: ``env=ant``, ``seed=3``,
    ``ct.tolerance=0.05``, ``checkpoint.every=10000``."""

    program: ProgramConfig = field(default_factory=ProgramConfig)
    run: RunConfig = field(default_factory=RunConfig)

    @classmethod
    def parse(cls, argv: list[str]) -> "Config":
        """Builds a validated, resolved Config from ``key=value`` strings."""
        return parse(argv)


INVOCATION = ("resume", "stop_after", "time_limit")  # how one call runs; not saved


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
        algo = chosen.pop("algo", values.get("algo", ProgramConfig.algo))
        labels.append(variant_label(algo, chosen))
    return tuple(labels)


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
                                 for item in list_items(key, text))
        elif key == "variants":
            listed = list_items(key, text)
        elif key in LEAVES:
            values[key] = parse_value(key, text)
        else:
            raise ConfigError(unknown_key_message(key))
    labels = _resolve_variants(values, sweep, listed)
    values["algo"] = parse_variant(labels[0])[0]
    values["env"] = ENV_ALIASES[values.get("env", "hopper")]
    if values.get("out") is None:
        stamp = time.strftime("%Y%m%d-%H%M%S")
        env = env_file_name(values["env"])
        named = values["algo"] if len(labels) == 1 else f"{len(labels)}-variants"
        values["out"] = f"runs/{env}-{named}-{stamp}"
    default_iterations, default_ls = SOLVER_DEFAULTS[values["env"]]
    if values.get("physics.iterations") is None:
        values["physics.iterations"] = default_iterations
    if values.get("physics.ls_iterations") is None:
        values["physics.ls_iterations"] = default_ls
    program = build(ProgramConfig, values)
    variants = []
    for label in labels:
        algo, settings = parse_variant(label)
        ct = dataclasses.replace(program.ct, **{k.split(".")[1]: v for k, v in settings.items()})
        variants.append(Variant(label, algo, ct))
    program = dataclasses.replace(program, variants=tuple(variants))
    config = Config(program=program, run=build(RunConfig, values))
    validate(config)
    return config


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


def _require(ok: bool, message: str):
    if not ok:
        raise ConfigError(message)


def validate(config: Config) -> None:
    """Raises ConfigError for the first setting that cannot make a run: a field's own rule
    (:mod:`ctjax.settings`), then the rules between fields."""
    cfg = config.program
    for settings, prefix in ((cfg, ""), (config.run, ""),
                             *((variant.ct, "ct.") for variant in cfg.variants)):
        broken = broken_rule(settings, prefix)
        _require(broken is None, broken)
    _require(cfg.train.warmup < cfg.steps,
             f"train.warmup={cfg.train.warmup} must be in [0, steps={cfg.steps})")
    holds = min(cfg.train.warmup, cfg.train.buffer_size, cfg.steps)
    _require(cfg.train.updates == "per_episode" or cfg.train.batch_size <= holds,
             f"train.batch_size={cfg.train.batch_size} is larger than the {holds} transitions "
             f"the buffer holds when learning starts; allowed: train.batch_size <= {holds} "
             "(min of train.warmup, train.buffer_size)")
    for variant in cfg.variants:
        _require(variant.ct.beta >= cfg.ct.beta_min,
                 f"ct.beta={variant.ct.beta} is below ct.beta_min={cfg.ct.beta_min}; allowed: "
                 f"[{cfg.ct.beta_min}, 1]")
    algos = sorted({variant.algo for variant in cfg.variants})
    _require({variant.learner for variant in cfg.variants} == {cfg.learner},
             f"the variants' algos {algos} mix learners; allowed: algos of one "
             "learner, e.g. sweep.algo=[sac,sac_ct]")
    final = cfg.eval.final_window, cfg.eval.final_every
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


def flatten(config: Config) -> dict:
    """The resolved config as saved in ``config.json``: ``{dotted.key: value}``, with
    ``variants`` as a list of labels and without the keys of one call (``INVOCATION``)."""
    program = {key: get(config.program, key) for key in PROGRAM_LEAVES}
    run = {key: get(config.run, key) for key in RUN_LEAVES if key not in INVOCATION}
    return {**program, "variants": list(config.program.labels), **run}


def changed(config: Config) -> dict:
    """The saved keys whose values differ from what the same env gets by default."""
    base = flatten(_parse([f"env={config.program.env}", f"out={config.run.out}"]))
    return {key: value for key, value in flatten(config).items() if base.get(key) != value}


def describe() -> list[tuple[str, str, str]]:
    """``(key, default, help)`` for every key, from the settings' fields: ``--help``."""
    rows = []
    for key, leaf in LEAVES.items():
        default = leaf.field.default if leaf.field.default is not dataclasses.MISSING else None
        allowed = f" (one of {', '.join(CHOICES[key])})" if key in CHOICES else ""
        shown = "none" if default is None else format_value(default)
        rows.append((key, shown, leaf.field.metadata["help"] + allowed))
    return rows
