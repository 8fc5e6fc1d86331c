"""Which MJX implementation steps the tasks' physics, and how much contact room MuJoCo Warp gets.

``physics.impl`` picks MJX's implementation for both task families:
- ``jax``: MJX's JAX physics, on any device, bitwise deterministic on CPU;
- ``warp``: MuJoCo Warp through MJX (``mjx.put_model(model, impl="warp")``), which needs
  ``warp-lang`` (the ``cuda12`` and ``cuda13`` extras) and is meant for a CUDA GPU;
- ``auto`` (the default): ``warp`` on a CUDA GPU where ``warp-lang`` is installed, for the
  tasks and program sizes whose learning step it makes at least 1.3x faster
  (:data:`WARP_FASTER`), else ``jax``.

MuJoCo Warp allocates its contacts and constraints once, at fixed sizes: ``naconmax`` contacts
shared by every world (env) of a program, and ``njmax`` constraint rows per world. Past either,
contacts are dropped and only the data's ``overflow`` bitmask says so; :func:`overflowed` reads
it after every env step, and the trainer counts the steps it flags per member, so that nothing
is lost silently. :data:`CAPACITY` holds each task's measured per-world maxima
(``experiments/results/warp-capacity/``), and :func:`capacity` scales them by the worlds of
one program with a margin.
"""

from __future__ import annotations

import contextlib
import importlib.util
import io
import math
import re
import sys
from dataclasses import dataclass
from typing import Any

import jax
import jax.numpy as jnp
import mujoco

from ctjax.errors import PhysicsError
from ctjax.tasks.solver import IMPLS

# MJX prints this on stdout when the optional warp-lang is absent, which is the JAX
# implementation's normal case; exactly this line is silenced, other output passes.
WARP_NOTICE = re.compile(r"^Failed to import (mujoco_)?warp: .*\n?", re.MULTILINE)


@contextlib.contextmanager
def without_warp_notice():
    printed = io.StringIO()
    with contextlib.redirect_stdout(printed):
        yield
    sys.stdout.write(WARP_NOTICE.sub("", printed.getvalue()))


with without_warp_notice():
    from mujoco import mjx

# MuJoCo Warp's OverflowType bits that mean a fixed capacity was exceeded (constraint rows,
# their Jacobian's non-zeros, broadphase pairs, narrowphase contacts, CCD contacts). The
# solver's iteration-limit bits are left out: reaching (iterations, ls_iterations) is what
# the cheap settings ask for, not a loss of contacts.
CAPACITY_BITS = (1 << 0) | (1 << 1) | (1 << 2) | (1 << 3) | (1 << 4)

# Per world: (the most contacts, the most constraint rows) that MuJoCo's own C step of the
# task's model reached under random actions, 32 episodes of 1000 env steps with no termination
# (experiments/capacity.py; experiments/results/warp-capacity/).
CAPACITY = {
    "hopper": (2, 11), "walker": (4, 20), "ant": (4, 21), "cheetah": (4, 17),
    "gym/hopper": (6, 22), "gym/walker": (7, 32), "gym/ant": (5, 24), "gym/cheetah": (6, 24),
}
MARGIN = 2  # room over the measured maxima, for gaits that random actions do not reach


# The tasks whose whole learning step MuJoCo Warp makes at least 1.3x faster than MJX's JAX
# physics on a GPU, each with the most members at which it was measured so (None: at every
# count measured). SAC+c.t. on an H200 (experiments/results/warp-physics/): Brax's hopper,
# walker and cheetah are 1.45-1.51x faster at 20 members but only 1.07-1.21x at 90, where the
# members' updates outweigh the physics; Brax's ant is slower at both (0.75x, 0.82x). The
# Gymnasium tasks are 4.9-9.8x faster at 20, and at 90 Warp's whole step (4.7-11.8 ms) is
# shorter than a fourth of their JAX physics alone (17.5-147 ms).
WARP_FASTER = {"hopper": 20, "walker": 20, "cheetah": 20, "gym/hopper": None,
               "gym/walker": None, "gym/ant": None, "gym/cheetah": None}


def warp_installed() -> bool:
    return importlib.util.find_spec("warp") is not None


def resolve(impl: str, task: str, backend: str | None = None,
            has_warp: bool | None = None, members: int = 1) -> str:
    """The implementation ``impl`` (one of :data:`IMPLS`) runs ``task`` on here, for a program
    of ``members``: ``jax`` or ``warp``. ``backend`` (JAX's default backend) and ``has_warp``
    default to this machine's."""
    backend = jax.default_backend() if backend is None else backend
    has_warp = warp_installed() if has_warp is None else has_warp
    if impl == "auto":
        faster = task in WARP_FASTER and (WARP_FASTER[task] is None
                                          or members <= WARP_FASTER[task])
        return "warp" if backend == "gpu" and has_warp and faster else "jax"
    if impl == "warp" and not has_warp:
        raise PhysicsError("physics.impl=warp needs warp-lang, which is not installed; "
                           "allowed here: jax or auto (the cuda12 and cuda13 extras bring it)")
    if impl not in IMPLS:
        raise PhysicsError(f"physics.impl={impl!r} is not allowed; allowed: {', '.join(IMPLS)}")
    return impl


@dataclass(frozen=True)
class Capacity:
    """MuJoCo Warp's allocation for one program: contacts of all worlds, rows per world."""
    naconmax: int
    njmax: int


def capacity(task: str, worlds: int, margin: int = MARGIN) -> Capacity:
    """The allocation for ``worlds`` envs of ``task`` stepped together: each world's measured
    maximum times ``margin``, the contacts summed over the worlds."""
    contacts, rows = CAPACITY[task]
    return Capacity(naconmax=max(1, worlds) * contacts * margin,
                    njmax=_round_up(rows * margin, 8))


def _round_up(value: int, multiple: int) -> int:
    return multiple * math.ceil(value / multiple)


def overflowed(data) -> jax.Array:
    """Whether the step that produced MJX ``data`` ran out of a fixed capacity (a bool per
    world); always False for the JAX implementation, whose sizes are exact."""
    bits = getattr(getattr(data, "_impl", None), "overflow", None)  # MJX's Warp data only
    if bits is None:
        return jnp.zeros((), bool)
    return (jnp.asarray(bits) & CAPACITY_BITS) != 0


def quiet_iteration_limits(model):
    """``model`` (an MJX Warp model) printing only the capacity overflows that
    :func:`overflowed` counts: MuJoCo Warp would otherwise print a line from the GPU each time
    the solver stops at its iteration limit, which the cheap settings do on every step."""
    option = getattr(model.opt, "_impl", None)
    if option is None or not hasattr(option, "warn_overflow"):
        return model
    return model.replace(opt=model.opt.replace(_impl=option.replace(warn_overflow=CAPACITY_BITS)))


def put(model: mujoco.MjModel, impl: str, task: str, worlds: int) -> tuple[Any, Any]:
    """``(MJX model, blank MJX data)`` of ``model`` for ``impl`` (``jax`` or ``warp``), the
    data sized for ``worlds`` envs of ``task`` stepped together. A step's data is the blank
    with the carried state put in: under vmap its unbatched fields are shared by every world,
    as MuJoCo Warp's contact arrays must be."""
    if impl == "warp":
        import warp

        warp.config.quiet = True  # else each kernel module prints a line as it loads
        room = capacity(task, worlds)
        with without_warp_notice():
            device_model = quiet_iteration_limits(mjx.put_model(model, impl="warp"))
            blank = mjx.make_data(model, impl="warp", naconmax=room.naconmax, njmax=room.njmax)
        return device_model, blank
    device_model = mjx.put_model(model)
    return device_model, mjx.make_data(device_model)


VERSIONED = ("jax", "jaxlib", "mujoco", "mujoco-mjx", "warp-lang", "brax", "flax", "optax")


def versions() -> dict[str, str]:
    """The installed versions of the packages that make a result, by distribution name
    (warp-lang only where installed)."""
    from importlib import metadata

    found = {}
    for name in VERSIONED:
        try:
            found[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            pass
    return found
