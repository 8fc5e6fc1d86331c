"""Background compilation: a program can run while the others still compile; runs of the
same programs in one process share them."""

import threading

import pytest

from ctjax import config, programs
from ctjax.console import Console
from tests.conftest import toy_run


class _Lowered:
    """Stands in for a lowered program; ``compile`` blocks until ``release`` is set."""

    def __init__(self, key):
        self.key, self.release, self.started = key, threading.Event(), threading.Event()

    def compile(self, compiler_options=None):
        self.started.set()
        assert self.release.wait(timeout=30)
        return f"executable {self.key}"


class _Lowering(dict):
    """A ``lower`` for :class:`programs.Compiling` that keeps each key's stand-in program."""

    def __call__(self, trainer, key, like, params, sharding):
        self[key] = _Lowered(key)
        return self[key]


@pytest.fixture
def lowered():
    return _Lowering()


KEYS = {("evaluate", None), ("learn", 40), ("warmup", 40), ("init", None)}


def test_programs_are_lowered_learning_first_and_evaluation_last(lowered):
    compiling = programs.Compiling(None, KEYS, None, None, None, {}, lower=lowered)
    assert list(lowered) == [("learn", 40), ("init", None), ("warmup", 40), ("evaluate", None)]
    assert compiling.missing == list(lowered)
    for program in lowered.values():
        program.release.set()
    compiling.wait_all()


def test_a_longer_learning_chunk_the_run_needs_first_is_lowered_first():
    keys = {("learn", 5000), ("learn", 10000), ("learn", 300), ("init", None)}
    assert programs.in_lowering_order(keys) == [("learn", 10000), ("learn", 5000),
                                                 ("learn", 300), ("init", None)]


def test_a_program_is_ready_while_the_learning_program_still_compiles(lowered):
    ready = {}
    compiling = programs.Compiling(None, KEYS, None, None, None, ready, lower=lowered)
    lowered["init", None].release.set()
    assert compiling.get(("init", None)) == "executable ('init', None)"
    assert not compiling.done and ("learn", 40) not in ready
    for program in lowered.values():
        program.release.set()
    assert compiling.wait_all() == {key: f"executable {key}" for key in KEYS}
    assert compiling.done and ready.keys() == KEYS
    assert 0 <= compiling.waited_s <= compiling.compile_s + 0.1


def test_the_wait_for_a_program_still_compiling_is_counted(lowered):
    compiling = programs.Compiling(None, KEYS, None, None, None, {}, lower=lowered)
    lowered["init", None].release.set()
    compiling.get(("init", None))
    before = compiling.waited_s
    release = threading.Timer(0.3, lowered["warmup", 40].release.set)
    release.start()
    compiling.get(("warmup", 40))
    assert compiling.waited_s - before >= 0.25
    for program in lowered.values():
        program.release.set()
    compiling.wait_all()
    assert compiling.waited_s <= compiling.compile_s + 0.1


def test_programs_already_compiled_are_neither_lowered_nor_waited_for(lowered):
    ready = {("learn", 40): "cached", ("evaluate", None): "cached too"}
    compiling = programs.Compiling(None, {("learn", 40), ("evaluate", None)}, None, None, None,
                                   ready, lower=lowered)
    assert lowered == {} and compiling.missing == [] and compiling.done
    assert compiling.get(("learn", 40)) == "cached"
    assert compiling.waited_s == 0 and compiling.compile_s == 0


def test_the_evaluation_compiles_only_once_the_learning_program_has(lowered):
    compiling = programs.Compiling(None, KEYS, None, None, None, {}, lower=lowered)
    for key in [("init", None), ("warmup", 40), ("evaluate", None)]:
        lowered[key].release.set()
    assert compiling.get(("warmup", 40)) == "executable ('warmup', 40)"
    assert not lowered["evaluate", None].started.wait(timeout=0.3)
    lowered["learn", 40].release.set()
    assert lowered["evaluate", None].started.wait(timeout=5)
    compiling.wait_all()


def test_a_second_run_of_the_same_program_in_one_process_compiles_nothing(tiny_args, capsys):
    first = tiny_args("seeds=2", "seed=0", out="first")
    assert toy_run(first, Console(config.Config.parse(first))) == 0
    assert "ctjax: compiling" in capsys.readouterr().out
    second = tiny_args("seeds=2", "seed=5", "checkpoint.every=40", out="second")
    assert toy_run(second, Console(config.Config.parse(second))) == 0
    printed = capsys.readouterr().out
    assert "ctjax: compiling" not in printed and "compile 0.0 s (waited 0.0 s)" in printed


def test_on_a_gpu_only_the_evaluation_compiles_without_gemm_autotuning_unless_xla_flags_set_it():
    assert programs.compile_options("evaluate", "gpu", "") == {"xla_gpu_autotune_level": 0}
    assert programs.compile_options("learn", "gpu", "") == {}
    assert programs.compile_options("evaluate", "gpu", "--xla_gpu_autotune_level=4") == {}
    assert programs.compile_options("evaluate", "cpu", "") == {}
