"""The run's compiled programs: lowered on the host, compiled by XLA in background threads,
and waited for only when the run reaches them.

A run has four programs, keyed ``(phase, length)``: ``("init", None)`` maps member params to
the initial state; ``("warmup", n)`` and ``("learn", n)`` take ``(state, params)`` and donate
the state; ``("evaluate", None)`` takes ``(state.agent, state.eval_key)`` and donates
nothing. Tracing holds the GIL, so the programs are lowered one after another, in
``LOWERING_ORDER``: the learning program, the longest compile, first; then the two the run
executes first, init and warm-up; the evaluation, needed at the end of the first learning
chunk, last. XLA compiles each in its own thread as soon as it is lowered, and the run starts
the init and the warm-up while the learning program is still compiling. The evaluation's
compile starts once the learning program's has finished (``COMPILED_AFTER``), so that it runs
beside the first learning chunk instead of taking CPU from the compile the run waits for.
On a GPU the evaluation compiles without GEMM autotuning (``compile_options``), unless
``XLA_FLAGS`` sets the level, so that its compile is done by that chunk's end. The warm-up
runs as several executions of a shorter program (``warmup_pieces``), with the card left
idle between them while the learning program autotunes (``warmed_up``), so that its
autotuning, which needs the GPU between executions, is not held back until the whole warm-up
has run.
"""

from __future__ import annotations

import os
import time
from concurrent.futures import Future, ThreadPoolExecutor

import jax

from ctjax import devices
from ctjax.members import member_params
from ctjax.train import compile_members

LOWERING_ORDER = ("learn", "init", "warmup", "evaluate")
COMPILED_AFTER = {"evaluate": "learn"}  # phase: the phase whose compile it waits for
WARMUP_PIECE = 50  # env steps per execution of the warm-up program
CARD_GAP_S = 0.005  # the card left idle after a warm-up piece while the autotuner waits for it


def warmup_pieces(steps: int) -> tuple[int, int]:
    """``(count, length)``: a warm-up of ``steps`` env steps as ``count`` executions of the
    ``length``-step warm-up program, one after another. Every GPU execution holds XLA's
    per-device lock in shared mode while its host side runs, and the GEMM autotuner takes it
    exclusively to time each fusion's candidates, one fusion at a time; a warm-up run as one
    10-16 s execution kept the learning program's compile waiting until its end (NOTES,
    "Probe: a host as slow as session 45's slowest"). Between pieces of ``WARMUP_PIECE`` steps,
    left idle by ``warmed_up``, the autotuner times the next fusion. A warm-up that is not a
    multiple of ``WARMUP_PIECE`` runs as one execution."""
    if steps > WARMUP_PIECE and steps % WARMUP_PIECE == 0:
        return steps // WARMUP_PIECE, WARMUP_PIECE
    return 1, steps


def program_key(phase: str, length: int) -> tuple[str, int]:
    """The program a segment of ``phase`` and ``length`` env steps runs: for the warm-up, the
    program of one piece (``warmup_pieces``)."""
    return (phase, warmup_pieces(length)[1]) if phase == "warmup" else (phase, length)


def warmed_up(program, state, params, steps: int, autotuning=lambda: False) -> tuple:
    """``(state, summaries)``: the warm-up of ``steps`` env steps, run as its pieces with the
    piece's compiled ``program``; one summary per piece, still on the device.

    While ``autotuning()`` says a compile beside it times kernels on the card, each piece is
    waited for and the card left idle for ``CARD_GAP_S`` before the next: dispatched back to
    back, the pieces held the autotuner out as one execution did; with the gap the learning
    program was ready at most 2.1 s after the warm-up instead of 4-9 s, and a cold run waited
    4-8 s less (NOTES, session 73). Once it says no, the rest go back to back."""
    summaries = []
    for _ in range(warmup_pieces(steps)[0]):
        state, summary = program(state, params)
        summaries.append(summary)
        if autotuning():
            jax.block_until_ready(state)
            time.sleep(CARD_GAP_S)
    return state, summaries


def placed(trainer, members, sharding):
    """``(params, like)``: the members' params on their devices and the initial state's
    shapes and shardings, the arguments every program is lowered for."""
    params = devices.place(member_params(members), sharding)
    return params, devices.abstract(jax.eval_shape(jax.vmap(trainer.init), params), sharding)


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
    evaluation's GEMMs untuned (level 0). Autotuning times candidate kernels on the GPU, and
    the evaluation compiles beside a learning chunk; its compile ended a few seconds after
    whichever chunk was running, and the run waited for it there (NOTES, change 11 and "Probe:
    the evaluation compiled without GEMM autotuning", which also has the evaluation's time at
    either level). A level in ``xla_flags`` (the ``XLA_FLAGS`` variable) is left to rule."""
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
    last compile finished (once ``done``). ``timeline()`` says, per program, where that time
    went: what the run waits for is the critical path through these events."""

    def __init__(self, trainer, keys, like, params, sharding, ready: dict):
        self.ready, self.waited_s = ready, 0.0
        self.missing = in_lowering_order(set(keys) - ready.keys())
        self._started = self._finished = time.perf_counter()
        self._futures: dict[tuple, Future] = {}
        self._events: dict[tuple, dict[str, float]] = {}
        self._times_kernels: dict[tuple, bool] = {}
        if not self.missing:
            return
        pool = ThreadPoolExecutor(max_workers=min(len(self.missing), os.cpu_count() or 1))
        backend, xla_flags = jax.default_backend(), os.environ.get("XLA_FLAGS", "")
        try:
            for key in self.missing:
                lowering = time.perf_counter()
                lowered = lowered_program(trainer, key, like, params, sharding)
                self._events[key] = {"lowered_s": time.perf_counter() - lowering}
                after = next((future for (phase, _), future in self._futures.items()
                              if phase == COMPILED_AFTER.get(key[0])), None)
                options = compile_options(key[0], backend, xla_flags)
                self._times_kernels[key] = (backend == "gpu" and "xla_gpu_autotune_level=0"
                                            not in xla_flags and options.get(
                                                "xla_gpu_autotune_level") != 0)
                self._futures[key] = pool.submit(_compiled_at, lowered, after, options)
        finally:
            pool.shutdown(wait=False)  # its threads end with their compiles
        self.waited_s = time.perf_counter() - self._started

    @property
    def done(self) -> bool:
        return not self._futures

    def autotuning(self, phase: str) -> bool:
        """Whether a program of ``phase`` is still compiling with its GEMM autotuning timing
        kernels on the card (on a GPU, at a level above 0)."""
        return any(key[0] == phase and self._times_kernels[key] and not future.done()
                   for key, future in self._futures.items())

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
            fetched = time.perf_counter()
            self.waited_s += fetched - waiting
            self._finished = max(self._finished, finished)
            self._events[key].update(compiled_at_s=finished - self._started,
                                     fetched_at_s=fetched - self._started,
                                     waited_s=fetched - waiting)
        return self.ready[key]

    def timeline(self) -> dict:
        """Per program this object lowered, named ``phase`` or ``phase_length``: its lowering
        time (``lowered_s``); once the run has fetched it, also when its compile finished and
        when the fetch returned (``compiled_at_s``, ``fetched_at_s``: seconds from the first
        lowering) and how long the fetch waited (``waited_s``)."""
        return {phase if length is None else f"{phase}_{length}":
                {name: round(seconds, 2) for name, seconds in events.items()}
                for (phase, length), events in self._events.items()}

    def wait_all(self) -> dict:
        """Every program, compiled: ``{key: executable}``."""
        for key in list(self._futures):
            self.get(key)
        return self.ready
