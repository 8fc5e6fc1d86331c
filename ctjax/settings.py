"""The typed settings of a run: frozen dataclasses, one per section, whose fields carry their
``--help`` text and the rule a value must keep (:func:`option`).

:class:`ProgramConfig` holds what shapes the compiled programs and :class:`RunConfig` what
only the run uses; :mod:`ctjax.config` parses ``key=value`` text into them. Each member variant is a
:class:`Variant`: its label, its algo and its c.t. settings, resolved once.
"""

from __future__ import annotations

import dataclasses
import typing
from dataclasses import dataclass, field
from typing import Callable, NamedTuple

from ctjax.tasks.solver import IMPLS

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


class Rule(NamedTuple):
    """What a setting's value must be: ``holds(value)``, else the error says ``says``."""
    holds: Callable[[typing.Any], bool]
    says: str


POSITIVE = Rule(lambda v: v > 0, "must be positive")
AT_LEAST_ONE = Rule(lambda v: v >= 1, "must be at least 1")
NON_NEGATIVE = Rule(lambda v: v >= 0, "must be non-negative")
FRACTION = Rule(lambda v: 0 < v <= 1, "must be in (0, 1]")


def option(default, help: str, rule: Rule | None = None):
    """A setting with its ``--help`` text and the :class:`Rule` its value keeps (none is
    always allowed where the field may be none)."""
    metadata = {"help": help, "rule": rule}
    if isinstance(default, type):
        return field(default_factory=default, metadata=metadata)
    return field(default=default, metadata=metadata)


@dataclass(frozen=True)
class PhysicsConfig:
    impl: str = option("auto", "MJX's physics: warp (MuJoCo Warp) on a CUDA GPU with warp-lang "
                       "where it is 1.3x faster (Gymnasium's tasks; Brax's hopper, walker and "
                       "cheetah up to 20 members), else jax; config.json records the one used")
    iterations: int | None = option(None, "MJX solver iterations; none: the env's default "
                                    "(ctjax/tasks/solver.py)", AT_LEAST_ONE)
    ls_iterations: int | None = option(None, "MJX line-search iterations; none: the env's "
                                       "default", AT_LEAST_ONE)
    episode_length: int = option(1000, "time limit in env steps (a truncation)", POSITIVE)


@dataclass(frozen=True)
class TrainConfig:
    batch_size: int = option(256, "transitions per gradient step", POSITIVE)
    buffer_size: int = option(1_000_000, "replay capacity; the buffer holds min(this, steps)",
                              POSITIVE)
    warmup: int = option(5000, "env steps of uniformly random actions before the first update",
                         NON_NEGATIVE)
    updates: str = option("per_step", "per_step: one update after each env step; "
                          "per_episode: an episode of L steps is followed by L updates")
    gamma: float = option(0.99, "discount", Rule(lambda v: 0 <= v < 1, "must be in [0, 1)"))
    tau: float = option(0.005, "polyak step of the target networks, every critic step",
                        FRACTION)
    hidden_size: int = option(256, "units per hidden layer of every MLP", POSITIVE)
    hidden_layers: int = option(2, "hidden layers of every MLP", POSITIVE)

    @property
    def hidden(self) -> tuple[int, ...]:
        """The widths of every MLP's hidden layers."""
        return (self.hidden_size,) * self.hidden_layers


@dataclass(frozen=True)
class SACConfig:
    lr: float = option(3e-4, "Adam learning rate of actor, critics and alpha", POSITIVE)
    init_alpha: float = option(1.0, "initial entropy temperature (tuned toward -|A|)", POSITIVE)


@dataclass(frozen=True)
class TD3Config:
    lr: float = option(1e-3, "Adam learning rate of actor and critics", POSITIVE)
    policy_delay: int = option(2, "critic steps per actor step", POSITIVE)
    target_noise: float = option(0.2, "std of the target policy's smoothing noise")
    noise_clip: float = option(0.5, "clip of that noise")
    explore_noise: float = option(0.1, "std of the exploration noise")


@dataclass(frozen=True)
class CTConfig:
    tolerance: float = option(0.1, "m of Eq. 5", Rule(lambda v: v > 0, "must be > 0"))
    beta: float = option(1.0, "initial beta when tuned, the fixed beta with tune_beta=false",
                         FRACTION)
    tune_beta: bool = option(True, "tune beta by Eqs. 4-5")
    beta_min: float = option(1e-3, "beta is clipped to [beta_min, 1]", FRACTION)
    beta_lr: float = option(3e-4, "Adam learning rate of log beta", POSITIVE)
    disc_lr: float = option(3e-4, "Adam learning rate of the discriminator (Eq. 2)", POSITIVE)
    pairs: str = option("consecutive", "random: the paper's (R) ablation")
    ratio: str = option("beta", "uniform: the paper's (U) ablation, eps ~ U[0, 1]")


@dataclass(frozen=True)
class EvalConfig:
    every: int = option(5000, "evaluate at every multiple of this, counted from step 0, "
                        "after the warm-up", POSITIVE)
    episodes: int = option(10, "deterministic episodes per evaluation", POSITIVE)
    final_window: int = option(1, "the run ends with this many evaluations (the paper's "
                               "score: 5) ...", POSITIVE)
    final_every: int = option(1000, "... this many steps apart", POSITIVE)


@dataclass(frozen=True)
class CheckpointConfig:
    every: int = option(50_000, "env steps between checkpoints (at the next chunk end)",
                        POSITIVE)
    every_s: float = option(600.0, "and seconds between checkpoints", POSITIVE)
    keep: int = option(2, "checkpoints kept", POSITIVE)


@dataclass(frozen=True)
class LogConfig:
    tensorboard: bool = option(False, "also write TensorBoard event files, per variant, under "
                               "RUN_DIR/tensorboard/")
    wandb: str | None = option(None, "also log to this Weights & Biases project (pip install "
                               "-e '.[wandb]'; WANDB_MODE=offline logs offline)")


@dataclass(frozen=True)
class Variant:
    """One variant of the members: its label (``sac_ct[ct.tolerance=0.05]``), its algo, and
    the c.t. settings it trains with (the run's, with the label's own on top)."""

    label: str
    algo: str
    ct: CTConfig

    @property
    def learner(self) -> str:
        return ALGOS[self.algo][0]

    @property
    def mixes(self) -> bool:
        """Whether it trains with continuous transitions."""
        return ALGOS[self.algo][1]


@dataclass(frozen=True)
class ProgramConfig:
    """What the compiled programs depend on: a run with the same ProgramConfig reuses them."""

    env: str = option("hopper", "the task: Brax's MJX port, or gym/NAME for Gymnasium's v4 "
                      "task on MJX; walker2d and halfcheetah name walker and cheetah")
    algo: str = option("sac_ct", "the learner, and _ct for continuous transitions")
    seeds: int = option(1, "members per variant", POSITIVE)
    steps: int = option(200_000, "env steps per member, warm-up included", POSITIVE)
    devices: int = option(0, "devices the members are sharded over; 0: all", NON_NEGATIVE)
    physics: PhysicsConfig = option(PhysicsConfig, "")
    train: TrainConfig = option(TrainConfig, "")
    sac: SACConfig = option(SACConfig, "")
    td3: TD3Config = option(TD3Config, "")
    ct: CTConfig = option(CTConfig, "")
    eval: EvalConfig = option(EvalConfig, "")
    variants: tuple[Variant, ...] = ()  # resolved by ctjax.config from sweep.* or variants=

    @property
    def learner(self) -> str:
        return ALGOS[self.algo][0]

    @property
    def labels(self) -> tuple[str, ...]:
        """The variants' labels, in member order."""
        return tuple(variant.label for variant in self.variants)

    @property
    def members(self) -> int:
        """Seeds x variants: the members the program trains at once."""
        return self.seeds * len(self.variants)


@dataclass(frozen=True)
class RunConfig:
    """What only the run uses: where it writes, its seeds, when it checkpoints and stops."""

    seed: int = option(0, "members of a variant use seeds seed, seed+1, ...", NON_NEGATIVE)
    out: str | None = option(None, "run directory (new or empty); none: "
                             "runs/<env>-<algo>-<time> (a sweep: <env>-<N>-variants-<time>)")
    checkpoint: CheckpointConfig = option(CheckpointConfig, "")
    log: LogConfig = option(LogConfig, "")
    resume: str | None = option(None, "a run directory to continue from its newest checkpoint")
    stop_after: int | None = option(None, "checkpoint and stop at the first chunk end at or "
                                    "after this many env steps", POSITIVE)
    time_limit: float | None = option(None, "checkpoint and stop at the first chunk end after "
                                      "this many seconds", POSITIVE)


class Leaf(NamedTuple):
    key: str  # dotted: train.warmup
    type: typing.Any  # int, float | None, ...
    field: dataclasses.Field


def leaves(cls, prefix: str = "") -> list[Leaf]:
    """Every setting of the dataclass ``cls`` and of its sections, in field order: what
    parsing, ``--help`` and ``config.json`` walk."""
    hints = typing.get_type_hints(cls)
    out = []
    for f in dataclasses.fields(cls):
        if dataclasses.is_dataclass(hints[f.name]):
            out += leaves(hints[f.name], f"{prefix}{f.name}.")
        elif "help" in f.metadata:
            out.append(Leaf(f"{prefix}{f.name}", hints[f.name], f))
    return out


def get(settings, key: str):
    """The value of the dotted ``key`` in ``settings``."""
    for part in key.split("."):
        settings = getattr(settings, part)
    return settings


def replace(settings, key: str, value):
    """``settings`` with the dotted ``key`` set to ``value``."""
    head, _, rest = key.partition(".")
    inner = replace(getattr(settings, head), rest, value) if rest else value
    return dataclasses.replace(settings, **{head: inner})


def build(cls, values: dict):
    """``cls()`` with the values of ``values`` whose dotted keys are its settings."""
    built = cls()
    for leaf in leaves(cls):
        if leaf.key in values:
            built = replace(built, leaf.key, values[leaf.key])
    return built


def broken_rule(settings, prefix: str = "") -> str | None:
    """The first value of ``settings`` that breaks its field's rule, as an error message."""
    for leaf in leaves(type(settings)):
        rule, value = leaf.field.metadata["rule"], get(settings, leaf.key)
        if rule is not None and value is not None and not rule.holds(value):
            optional = type(None) in getattr(leaf.type, "__args__", ())
            return f"{prefix}{leaf.key}={value} {rule.says}" + (" (or none)" * optional)
    return None
