"""Typed run configuration: parsed from ``key=value`` overrides, validated and resolved once.

A run is described by one frozen :class:`Config`. :func:`parse` turns command-line overrides
(``env=ant algo=sac_ct ct.tolerance=0.05 seeds=8 sweep.ct.tolerance=[0.05,0.1]``) into it, and
every problem is raised as :class:`ConfigError`, whose one-line message names the key, the bad
value and what is allowed. Nothing is mutated after :func:`parse` returns.
"""

from __future__ import annotations

import dataclasses
import time
import typing
from dataclasses import dataclass, field

from ctjax.solver import SOLVER_DEFAULTS

ENV_ALIASES = {"hopper": "hopper", "walker": "walker", "walker2d": "walker", "ant": "ant",
               "cheetah": "cheetah", "halfcheetah": "cheetah"}
# algo -> (learner, continuous transitions on)
ALGOS = {"sac": ("sac", False), "sac_ct": ("sac", True), "td3": ("td3", False),
         "td3_ct": ("td3", True)}
CHOICES = {"env": tuple(ENV_ALIASES), "algo": tuple(ALGOS),
           "ct.pairs": ("consecutive", "random"), "ct.ratio": ("beta", "uniform")}
# Keys whose values may differ between members of one compiled program (DESIGN §2).
SWEEPABLE = ("algo", "ct.tolerance", "ct.beta", "ct.tune_beta", "ct.pairs", "ct.ratio")


class ConfigError(ValueError):
    """Bad user input; the message is a single line meant for the terminal."""


@dataclass(frozen=True)
class PhysicsConfig:
    iterations: int | None = None  # none: the env's measured default (solver.SOLVER_DEFAULTS)
    ls_iterations: int | None = None
    episode_length: int = 1000


@dataclass(frozen=True)
class TrainConfig:
    batch_size: int = 256
    buffer_size: int = 1_000_000
    warmup: int = 5000  # uniformly random actions before the first update
    gamma: float = 0.99
    tau: float = 0.005
    hidden_size: int = 256
    hidden_layers: int = 2


@dataclass(frozen=True)
class SACConfig:
    lr: float = 3e-4
    init_alpha: float = 1.0


@dataclass(frozen=True)
class TD3Config:
    lr: float = 1e-3
    policy_delay: int = 2
    target_noise: float = 0.2
    noise_clip: float = 0.5
    explore_noise: float = 0.1


@dataclass(frozen=True)
class CTConfig:
    tolerance: float = 0.1
    beta: float = 1.0  # initial beta when tuned, the value itself when tune_beta=false
    tune_beta: bool = True
    beta_min: float = 1e-3
    beta_lr: float = 3e-4
    disc_lr: float = 3e-4
    pairs: str = "consecutive"
    ratio: str = "beta"


@dataclass(frozen=True)
class EvalConfig:
    every: int = 5000
    episodes: int = 10


@dataclass(frozen=True)
class CheckpointConfig:
    every: int = 50_000  # env steps between checkpoints (taken at the next chunk end)
    keep: int = 2


@dataclass(frozen=True)
class Config:
    env: str = "hopper"
    algo: str = "sac_ct"
    seed: int = 0
    seeds: int = 1
    steps: int = 200_000
    devices: int = 0  # devices the members are sharded over; 0: all (ctjax.devices)
    out: str | None = None  # none: runs/<env>-<algo>-<time>, resolved by parse()
    physics: PhysicsConfig = field(default_factory=PhysicsConfig)
    train: TrainConfig = field(default_factory=TrainConfig)
    sac: SACConfig = field(default_factory=SACConfig)
    td3: TD3Config = field(default_factory=TD3Config)
    ct: CTConfig = field(default_factory=CTConfig)
    eval: EvalConfig = field(default_factory=EvalConfig)
    checkpoint: CheckpointConfig = field(default_factory=CheckpointConfig)
    sweep: tuple[tuple[str, tuple], ...] = ()  # ((key, (value, ...)), ...) in command order

    @property
    def learner(self) -> str:
        return ALGOS[self.algo][0]


def _leaf_types(cls, prefix="") -> dict[str, type]:
    hints = typing.get_type_hints(cls)
    out = {}
    for f in dataclasses.fields(cls):
        hint = hints[f.name]
        if dataclasses.is_dataclass(hint):
            out.update(_leaf_types(hint, f"{prefix}{f.name}."))
        elif f.name != "sweep":
            out[f"{prefix}{f.name}"] = hint
    return out


LEAVES = _leaf_types(Config)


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


def _parse_list(key: str, text: str) -> tuple:
    inner = text.strip()
    if not (inner.startswith("[") and inner.endswith("]")) or not inner[1:-1].strip():
        raise ConfigError(f"sweep.{key}={text!r} is not a list; write e.g. sweep.{key}=[a,b]")
    return tuple(parse_value(key, item) for item in inner[1:-1].split(","))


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


def parse(argv: list[str]) -> Config:
    """Builds a validated, resolved Config from ``key=value`` strings."""
    values, sweep = {}, {}
    for arg in argv:
        key, sep, text = arg.partition("=")
        if not sep or not key:
            raise ConfigError(f"{arg!r} is not key=value; e.g. env=hopper algo=sac_ct seeds=8")
        if key.startswith("sweep."):
            swept = key[len("sweep."):]
            if swept not in SWEEPABLE:
                raise ConfigError(f"{key} cannot be swept; allowed: "
                                  + ", ".join(f"sweep.{k}" for k in SWEEPABLE))
            sweep[swept] = _parse_list(swept, text)
        elif key in LEAVES:
            values[key] = parse_value(key, text)
        else:
            raise ConfigError(f"unknown key {key!r}; allowed: {', '.join(sorted(LEAVES))}, "
                              "sweep.<key>")
    if "algo" in sweep:
        values["algo"] = sweep["algo"][0]
    values["env"] = ENV_ALIASES[values.get("env", "hopper")]
    if values.get("out") is None:
        stamp = time.strftime("%Y%m%d-%H%M%S")
        values["out"] = f"runs/{values['env']}-{values.get('algo', 'sac_ct')}-{stamp}"
    default_iterations, default_ls = SOLVER_DEFAULTS[values["env"]]
    if values.get("physics.iterations") is None:
        values["physics.iterations"] = default_iterations
    if values.get("physics.ls_iterations") is None:
        values["physics.ls_iterations"] = default_ls
    config = dataclasses.replace(_build(Config, values), sweep=tuple(sweep.items()))
    validate(config)
    return config


def _require(ok: bool, message: str):
    if not ok:
        raise ConfigError(message)


def validate(cfg: Config) -> None:
    """Raises ConfigError for the first setting that cannot make a run."""
    positive = {"steps": cfg.steps, "seeds": cfg.seeds, "train.batch_size": cfg.train.batch_size,
                "train.buffer_size": cfg.train.buffer_size, "eval.every": cfg.eval.every,
                "eval.episodes": cfg.eval.episodes, "train.hidden_size": cfg.train.hidden_size,
                "train.hidden_layers": cfg.train.hidden_layers,
                "physics.episode_length": cfg.physics.episode_length,
                "td3.policy_delay": cfg.td3.policy_delay, "sac.lr": cfg.sac.lr,
                "td3.lr": cfg.td3.lr, "ct.beta_lr": cfg.ct.beta_lr, "ct.disc_lr": cfg.ct.disc_lr,
                "sac.init_alpha": cfg.sac.init_alpha, "checkpoint.every": cfg.checkpoint.every,
                "checkpoint.keep": cfg.checkpoint.keep}
    for key, value in positive.items():
        _require(value > 0, f"{key}={value} must be positive")
    for key in ("physics.iterations", "physics.ls_iterations"):
        value = getattr(cfg.physics, key.split(".")[1])
        _require(value is None or value >= 1, f"{key}={value} must be at least 1 (or none)")
    _require(cfg.seed >= 0, f"seed={cfg.seed} must be non-negative")
    _require(cfg.devices >= 0, f"devices={cfg.devices} must be non-negative (0: all)")
    _require(0 <= cfg.train.gamma < 1, f"train.gamma={cfg.train.gamma} must be in [0, 1)")
    _require(0 < cfg.train.tau <= 1, f"train.tau={cfg.train.tau} must be in (0, 1]")
    _require(0 <= cfg.train.warmup < cfg.steps,
             f"train.warmup={cfg.train.warmup} must be in [0, steps={cfg.steps})")
    holds = min(cfg.train.warmup, cfg.train.buffer_size, cfg.steps)
    _require(cfg.train.batch_size <= holds,
             f"train.batch_size={cfg.train.batch_size} is larger than the {holds} transitions "
             f"the buffer holds when learning starts; allowed: train.batch_size <= {holds} "
             "(min of train.warmup, train.buffer_size)")
    sweep = dict(cfg.sweep)
    for tolerance in sweep.get("ct.tolerance", (cfg.ct.tolerance,)):
        _require(tolerance > 0, f"ct.tolerance={tolerance} must be > 0")
    _require(0 < cfg.ct.beta_min <= 1, f"ct.beta_min={cfg.ct.beta_min} must be in (0, 1]")
    for beta in sweep.get("ct.beta", (cfg.ct.beta,)):
        _require(0 < beta <= 1, f"ct.beta={beta} must be in (0, 1]")
        _require(beta >= cfg.ct.beta_min,
                 f"ct.beta={beta} is below ct.beta_min={cfg.ct.beta_min}; allowed: "
                 f"[{cfg.ct.beta_min}, 1]")
    learners = {ALGOS[algo][0] for algo in sweep.get("algo", (cfg.algo,))}
    _require(learners == {cfg.learner},
             f"sweep.algo={list(sweep.get('algo', ()))} mixes learners; allowed: algos of one "
             "learner, e.g. sweep.algo=[sac,sac_ct]")
    if cfg.learner == "td3":
        delay = cfg.td3.policy_delay
        for key, value in (("eval.every", cfg.eval.every),
                           ("steps - train.warmup", cfg.steps - cfg.train.warmup)):
            _require(value % delay == 0,
                     f"{key}={value} must be a multiple of td3.policy_delay={delay}")


def flatten(cfg: Config) -> dict:
    """The resolved config as ``{dotted.key: value}``, sweep included as lists."""
    out = {key: _get(cfg, key) for key in LEAVES}
    out.update({f"sweep.{key}": list(values) for key, values in cfg.sweep})
    return out


def _get(cfg, dotted: str):
    for part in dotted.split("."):
        cfg = getattr(cfg, part)
    return cfg
