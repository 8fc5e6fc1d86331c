"""The run's compiled programs: lowered on the host, compiled by XLA in background threads,
and waited for only when the run reaches them.

A run has four programs, keyed ``(phase, length)``: ``("init", None)`` maps member params to
the initial state; ``("warmup", n)`` and ``("learn", n)`` take ``(state, params)`` and donate
the state; ``("evaluate", None)`` takes ``(state.agent, state.eval_key)`` and donates nothing.
Tracing holds the GIL, so the programs are lowered one after another, in ``LOWERING_ORDER``:
the learning program, the longest compile, first; then the two the run executes first, init
and warm-up; the evaluation, needed at the end of the first learning chunk, last. XLA compiles
each in its own thread as soon as it is lowered, so the init and the warm-up run while the
learning program still compiles. The evaluation's compile starts once the learning program's
has finished (``COMPILED_AFTER``), so that it runs beside the first learning chunk instead of
taking CPU from the compile the run waits for; on a GPU it skips GEMM autotuning
(``compile_options``), which would otherwise time kernels on the card while the chunk holds it.
"""

from __future__ import annotations

import os
import time
from concurrent.futures import Future, ThreadPoolExecutor

import jax

from ctjax import devices
from ctjax.members import expand, member_params
from ctjax.trainer import compile_members

LOWERING_ORDER = ("learn", "init", "warmup", "evaluate")
COMPILED_AFTER = {"evaluate": "learn"}  # phase: the phase whose compile it waits for


def placed(trainer, members, sharding):
    """``(params, like)``: the members' params on their devices and the initial state's
    shapes and shardings, the arguments every program is lowered for."""
    params = devices.place(member_params(members), sharding)
    return params, devices.abstract(jax.eval_shape(jax.vmap(trainer.init), params), sharding)


def build(trainer, program, seed: int = 0):
    """``(members, sharding, params, like)``: the members of ``program`` (seeds from
    ``seed``), sharded over its devices, and what every program of ``trainer`` is lowered
    for (:func:`placed`)."""
    members = expand(program, seed)
    sharding = devices.member_sharding(len(members), program.devices)
    return (members, sharding, *placed(trainer, members, sharding))


def lowered_program(trainer, key, like, params, sharding):
    """The program of ``key = (phase, length)``, lowered for ``like`` and ``params``."""
    phase, length = key
    if phase in ("warmup", "learn"):
        return compile_members(getattr(trainer, phase), length, sharding).lower(like, params)
    args = (params,) if phase == "init" else (like.agent, like.eval_key)
    return jax.jit(jax.vmap(getattr(trainer, phase)), in_shardings=sharding,
                   out_shardings=sharding).lower(*args)


def in_lowering_order(keys) -> list:
    """``keys`` by ``LOWERING_ORDER``; of two learning programs the longer first, since every
    chunk of a run but the last has the longest length (``eval.every``)."""
    return sorted(keys, key=lambda key: (LOWERING_ORDER.index(key[0]), -(key[1] or 0)))


def compile_options(phase: str, backend: str, xla_flags: str) -> dict:
    """XLA options for the compile of ``phase``'s program on ``backend``: on a GPU, the
    evaluation's GEMMs untuned (level 0). Its compile runs beside a learning chunk, and the
    autotuner's timing runs would wait for that chunk and then hold the run; the evaluation
    is a small part of a run, so untuned kernels cost little. A level in ``xla_flags`` (the
    ``XLA_FLAGS`` variable) is left to rule."""
    if phase != "evaluate" or backend != "gpu" or "xla_gpu_autotune_level" in xla_flags:
        return {}
    return {"xla_gpu_autotune_level": 0}


def _compiled_at(lowered, after: Future | None = None, options: dict | None = None) -> tuple:
    if after is not None:
        after.exception()  # waits; a failed compile raises where its own program is fetched
    executable = lowered.compile(compiler_options=options or None)
    return executable, time.perf_counter()


class Compiling:
    """The programs of ``keys`` not yet in ``ready``, lowered now and compiling in threads.

    ``get(key)`` returns a program, first waiting for its compile if it is still running, and
    adds it to ``ready`` (a cache that outlives this object). ``waited_s`` is the time the
    caller, and so the accelerator, sat idle for the compiler: the lowering here and the waits
    in ``get`` (``get(key, running=arrays)`` first waits for ``arrays``, still being computed,
    and leaves that time out). ``compile_s`` is the wall time from the first lowering to the
    last compile finished (once ``done``). ``lower`` makes a key's lowered program
    (:func:`lowered_program`'s arguments)."""

    def __init__(self, trainer, keys, like, params, sharding, ready: dict,
                 lower=lowered_program):
        self.ready, self.waited_s = ready, 0.0
        self.missing = in_lowering_order(set(keys) - ready.keys())
        self._started = self._finished = time.perf_counter()
        self._futures: dict[tuple, Future] = {}
        if not self.missing:
            return
        pool = ThreadPoolExecutor(max_workers=min(len(self.missing), os.cpu_count() or 1))
        backend, xla_flags = jax.default_backend(), os.environ.get("XLA_FLAGS", "")
        try:
            for key in self.missing:
                lowered = lower(trainer, key, like, params, sharding)
                after = next((future for (phase, _), future in self._futures.items()
                              if phase == COMPILED_AFTER.get(key[0])), None)
                options = compile_options(key[0], backend, xla_flags)
                self._futures[key] = pool.submit(_compiled_at, lowered, after, options)
        finally:
            pool.shutdown(wait=False)  # its threads end with their compiles
        self.waited_s = time.perf_counter() - self._started

    @property
    def done(self) -> bool:
        return not self._futures

    @property
    def compile_s(self) -> float:
        return self._finished - self._started

    def get(self, key, running=None):
        future = self._futures.pop(key, None)
        if future is not None:
            if running is not None and not future.done():
                jax.block_until_ready(running)
            waiting = time.perf_counter()
            self.ready[key], finished = future.result()
            self.waited_s += time.perf_counter() - waiting
            self._finished = max(self._finished, finished)
        return self.ready[key]

    def wait_all(self) -> dict:
        """Every program, compiled: ``{key: executable}``."""
        for key in list(self._futures):
            self.get(key)
        return self.ready
