"""Background compilation: a program can run while the others still compile; runs of the
same programs in one process share them."""

import threading

import pytest

from ctjax import config, programs, run


class _Lowered:
    """Stands in for a lowered program; ``compile`` blocks until ``release`` is set."""

    def __init__(self, key):
        self.key, self.release, self.started = key, threading.Event(), threading.Event()

    def compile(self, compiler_options=None):
        self.started.set()
        assert self.release.wait(timeout=30)
        return f"executable {self.key}"


@pytest.fixture
def lowered(monkeypatch):
    made = {}

    def lower(trainer, key, like, params, sharding):
        made[key] = _Lowered(key)
        return made[key]

    monkeypatch.setattr(programs, "lowered_program", lower)
    return made


KEYS = {("evaluate", None), ("learn", 40), ("warmup", 40), ("init", None)}


def test_programs_are_lowered_learning_first_and_evaluation_last(lowered):
    compiling = programs.Compiling(None, KEYS, None, None, None, {})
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
    compiling = programs.Compiling(None, KEYS, None, None, None, ready)
    lowered["init", None].release.set()
    assert compiling.get(("init", None)) == "executable ('init', None)"
    assert not compiling.done and ("learn", 40) not in ready
    for program in lowered.values():
        program.release.set()
    assert compiling.wait_all() == {key: f"executable {key}" for key in KEYS}
    assert compiling.done and ready.keys() == KEYS
    assert 0 <= compiling.waited_s <= compiling.compile_s + 0.1


def test_the_timeline_shows_the_run_waiting_for_a_program_still_compiling(lowered):
    compiling = programs.Compiling(None, KEYS, None, None, None, {})
    lowered["init", None].release.set()
    compiling.get(("init", None))
    release = threading.Timer(0.3, lowered["warmup", 40].release.set)
    release.start()
    compiling.get(("warmup", 40))
    timeline = compiling.timeline()
    assert set(timeline) == {"learn_40", "init", "warmup_40", "evaluate"}
    assert set(timeline["learn_40"]) == {"lowered_s"}  # lowered, not fetched yet
    warmup, init = timeline["warmup_40"], timeline["init"]
    assert warmup["waited_s"] >= 0.25 and init["waited_s"] < 0.25
    assert warmup["compiled_at_s"] <= warmup["fetched_at_s"]
    assert init["fetched_at_s"] + 0.25 <= warmup["fetched_at_s"]
    for program in lowered.values():
        program.release.set()
    compiling.wait_all()
    assert sum(t["waited_s"] for t in compiling.timeline().values()) <= compiling.waited_s + 0.05


def test_programs_already_compiled_are_neither_lowered_nor_waited_for(lowered):
    ready = {("learn", 40): "cached", ("evaluate", None): "cached too"}
    compiling = programs.Compiling(None, {("learn", 40), ("evaluate", None)}, None, None, None,
                                   ready)
    assert lowered == {} and compiling.missing == [] and compiling.done
    assert compiling.get(("learn", 40)) == "cached"
    assert compiling.waited_s == 0 and compiling.compile_s == 0 and compiling.timeline() == {}


def test_the_evaluation_compiles_only_once_the_learning_program_has(lowered):
    compiling = programs.Compiling(None, KEYS, None, None, None, {})
    for key in [("init", None), ("warmup", 40), ("evaluate", None)]:
        lowered[key].release.set()
    assert compiling.get(("warmup", 40)) == "executable ('warmup', 40)"
    assert not lowered["evaluate", None].started.wait(timeout=0.3)
    lowered["learn", 40].release.set()
    assert lowered["evaluate", None].started.wait(timeout=5)
    compiling.wait_all()


def test_runs_that_differ_in_seed_directory_or_checkpoints_share_their_programs():
    base = ["env=hopper", "seeds=2", "steps=120", "train.warmup=40", "train.batch_size=16"]
    same = [config.parse([*base, "seed=3", "out=a"]),
            config.parse([*base, "seed=4", "out=b", "checkpoint.every=40", "checkpoint.keep=1"])]
    assert run.program_config(same[0]) == run.program_config(same[1])
    for other in (["steps=160"], ["eval.every=40"], ["train.hidden_size=16"]):
        assert run.program_config(config.parse([*base, "out=a", *other])) != run.program_config(
            same[0]), other


def test_on_a_gpu_only_the_evaluation_compiles_without_gemm_autotuning_unless_xla_flags_set_it():
    assert programs.compile_options("evaluate", "gpu", "") == {"xla_gpu_autotune_level": 0}
    assert programs.compile_options("learn", "gpu", "") == {}
    assert programs.compile_options("evaluate", "gpu", "--xla_gpu_autotune_level=4") == {}
    assert programs.compile_options("evaluate", "cpu", "") == {}


@pytest.mark.parametrize("steps, pieces", [(5000, (100, 50)), (100, (2, 50)), (50, (1, 50)),
                                           (40, (1, 40)), (130, (1, 130)), (0, (1, 0))])
def test_a_warmup_runs_in_pieces_of_fifty_steps_when_fifty_divides_it(steps, pieces):
    assert programs.warmup_pieces(steps) == pieces
    count, length = pieces
    assert programs.program_key("warmup", steps) == ("warmup", length)
    assert count * length == steps


def test_a_learning_compile_autotunes_on_the_card_until_it_ends_on_a_gpu_only(lowered,
                                                                            monkeypatch):
    monkeypatch.setattr(programs.jax, "default_backend", lambda: "gpu")
    compiling = programs.Compiling(None, KEYS, None, None, None, {})
    assert compiling.autotuning("learn")
    assert not compiling.autotuning("evaluate")  # level 0: nothing timed on the card
    lowered["learn", 40].release.set()
    compiling.get(("learn", 40))
    assert not compiling.autotuning("learn")
    monkeypatch.setenv("XLA_FLAGS", "--xla_gpu_autotune_level=0")
    untuned = programs.Compiling(None, {("learn", 30)}, None, None, None, {})
    monkeypatch.setattr(programs.jax, "default_backend", lambda: "cpu")
    monkeypatch.delenv("XLA_FLAGS")
    on_cpu = programs.Compiling(None, {("learn", 20)}, None, None, None, {})
    assert not untuned.autotuning("learn") and not on_cpu.autotuning("learn")
    for program in lowered.values():
        program.release.set()
    for each in (compiling, untuned, on_cpu):
        each.wait_all()
