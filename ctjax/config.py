"""Typed run configuration: parsed from ``key=value`` overrides, validated and resolved once.

A run is described by one frozen :class:`Config`. :func:`parse` turns command-line overrides
(``env=ant algo=sac_ct ct.tolerance=0.05 seeds=8 sweep.ct.tolerance=[0.05,0.1]``) into it, and
every problem is raised as :class:`ConfigError`, whose one-line message names the key, the bad
value and what is allowed. Nothing is mutated after :func:`parse` returns.

The members' variants are resolved here too: ``sweep.KEY=[...]`` lists make their Cartesian
product, and ``variants=[...]`` lists them one by one, each written as its label, e.g.
``variants=[sac,sac_ct,sac_ct[ct.tolerance=0.05],sac_ct[ct.tune_beta=false,ct.beta=0.3]]``.
Either way ``Config.variants`` holds the labels, ``algo[key=value ...]``.
"""

from __future__ import annotations

import dataclasses
import itertools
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
# Keys whose values may differ between members of one compiled program: they are array leaves
# of the members' params, not shapes or code.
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
    every: int = 5000  # at every multiple of it, counted from step 0, after the warm-up
    episodes: int = 10
    final_window: int = 1  # the run ends with this many evaluations ...
    final_every: int = 1000  # ... this many steps apart (the paper's score window: 5, 1000)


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
    variants: tuple[str, ...] = ()  # labels, resolved by parse() from sweep.* or variants=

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
        elif f.name != "variants":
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
        algo = chosen.pop("algo", values.get("algo", Config.algo))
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


def parse(argv: list[str]) -> Config:
    """Builds a validated, resolved Config from ``key=value`` strings."""
    values, sweep, listed = {}, {}, None
    for arg in argv:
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
            raise ConfigError(f"unknown key {key!r}; allowed: {', '.join(sorted(LEAVES))}, "
                              "sweep.<key>, variants")
    variants = _resolve_variants(values, sweep, listed)
    values["algo"] = parse_variant(variants[0])[0]
    values["env"] = ENV_ALIASES[values.get("env", "hopper")]
    if values.get("out") is None:
        stamp = time.strftime("%Y%m%d-%H%M%S")
        values["out"] = f"runs/{values['env']}-{values.get('algo', 'sac_ct')}-{stamp}"
    default_iterations, default_ls = SOLVER_DEFAULTS[values["env"]]
    if values.get("physics.iterations") is None:
        values["physics.iterations"] = default_iterations
    if values.get("physics.ls_iterations") is None:
        values["physics.ls_iterations"] = default_ls
    config = dataclasses.replace(_build(Config, values), variants=variants)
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
    if cfg.learner == "td3":
        delay = cfg.td3.policy_delay
        for phase, length, end in schedule(cfg):
            _require(phase == "warmup" or length % delay == 0,
                     f"the learning segment ending at step {end} is {length} steps, not a "
                     f"multiple of td3.policy_delay={delay}; allowed: train.warmup, eval.every "
                     "and eval.final_every that keep segments multiples of it")


def variant_ct(cfg: Config, label: str) -> CTConfig:
    """The c.t. settings of the variant ``label``: ``cfg.ct`` with the label's settings."""
    _, settings = parse_variant(label)
    return dataclasses.replace(cfg.ct, **{k.split(".")[1]: v for k, v in settings.items()})


def evaluation_steps(cfg: Config) -> list[int]:
    """The steps after which the members are evaluated: every multiple of ``eval.every``
    counted from step 0 that lies after the warm-up, and the run's final window of
    ``eval.final_window`` evaluations ``eval.final_every`` apart, ending at ``steps``."""
    every = range(cfg.eval.every * (cfg.train.warmup // cfg.eval.every + 1), cfg.steps + 1,
                  cfg.eval.every)
    final = (cfg.steps - i * cfg.eval.final_every for i in range(cfg.eval.final_window))
    return sorted({*every, *(step for step in final if step > cfg.train.warmup)})


def schedule(cfg: Config) -> list[tuple[str, int, int]]:
    """``(phase, env steps, step at its end)``: the warm-up, then learning segments that end at
    the evaluation steps (:func:`evaluation_steps`)."""
    segments, done = [("warmup", cfg.train.warmup, cfg.train.warmup)], cfg.train.warmup
    for end in evaluation_steps(cfg):
        segments.append(("learn", end - done, end))
        done = end
    return segments


def flatten(cfg: Config) -> dict:
    """The resolved config as ``{dotted.key: value}``, with ``variants`` as a list of labels."""
    return {**{key: _get(cfg, key) for key in LEAVES}, "variants": list(cfg.variants)}


def _get(cfg, dotted: str):
    for part in dotted.split("."):
        cfg = getattr(cfg, part)
    return cfg
