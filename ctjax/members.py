"""Members: the seeds x variants that one compiled program trains side by side.

The variants are the config's (``ProgramConfig.variants``, from ``sweep.*`` or ``variants=``); each
variant gets ``seeds`` members with seeds ``seed, seed + 1, ...``. Everything that differs
between members is an array leaf of :class:`MemberParams` and is vmapped.
"""

from __future__ import annotations

from dataclasses import dataclass

import jax
import numpy as np
from flax import struct

from ctjax.settings import CTConfig, ProgramConfig
from ctjax.transitions import MixingParams


@struct.dataclass
class MemberParams:
    seed: jax.Array  # int32
    mixing: MixingParams


@dataclass(frozen=True)
class Member:
    index: int
    seed: int
    variant: str
    mixes: bool  # trains with continuous transitions
    ct: CTConfig


def uses_mixing(cfg: ProgramConfig) -> bool:
    """Whether any member of ``cfg`` trains with continuous transitions."""
    return any(variant.mixes for variant in cfg.variants)


def expand(cfg: ProgramConfig, seed: int = 0) -> list[Member]:
    """Every member: for each variant in order, ``cfg.seeds`` members with seeds ``seed``,
    ``seed + 1``, ..."""
    members = []
    for variant in cfg.variants:
        for offset in range(cfg.seeds):
            members.append(Member(index=len(members), seed=seed + offset, variant=variant.label,
                                  mixes=variant.mixes, ct=variant.ct))
    return members


def member_params(members: list[Member]) -> MemberParams:
    """Stacks the members' settings into arrays with a leading [members] axis."""
    column = lambda f, dtype: np.asarray([f(m) for m in members], dtype)
    mixing = MixingParams(
        enabled=column(lambda m: m.mixes, bool),
        tolerance=column(lambda m: m.ct.tolerance, np.float32),
        beta=column(lambda m: m.ct.beta, np.float32),
        tune_beta=column(lambda m: m.ct.tune_beta, bool),
        random_pairs=column(lambda m: m.ct.pairs == "random", bool),
        uniform_ratio=column(lambda m: m.ct.ratio == "uniform", bool),
    )
    return MemberParams(seed=column(lambda m: m.seed, np.int32), mixing=mixing)
