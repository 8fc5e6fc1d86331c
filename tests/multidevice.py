"""Runs the same tiny toy-env runs on 1, 2 and 4 of 4 forced CPU devices and writes what
``test_devices`` compares. Run as ``python -m tests.multidevice OUT`` with
``XLA_FLAGS=--xla_force_host_platform_device_count=4`` (the device count is fixed at start-up,
so this cannot run inside the pytest process)."""

from __future__ import annotations

import contextlib
import io
import json
import sys
from pathlib import Path

import jax
import numpy as np

from ctjax import config, programs, runner
from ctjax.train import main as train
from tests.conftest import TINY, TOY, override, toy_run


def initial_states_identical(argv: list[str]) -> bool:
    states = []
    for count in (1, 4):
        cfg = config.parse([*argv, f"devices={count}"])
        trainer, _ = runner._programs(cfg.program, TOY)
        _, sharding, params, _ = programs.build(trainer, cfg.program, cfg.run.seed)
        state = programs.lowered_program(trainer, ("init", None), None, params, sharding).compile()(
            params)
        assert len(state.buffer.size.sharding.device_set) == count
        states.append(jax.device_get(state))
    return all(jax.tree.leaves(jax.tree.map(np.array_equal, *states)))


def main(out: Path) -> None:
    argv = [*TINY, "algo=sac_ct", "seeds=4", "checkpoint.every=40"]
    report = {"devices": jax.device_count(), "initial_identical": initial_states_identical(argv)}
    for name, extra in [("one", ["devices=1"]), ("four", ["devices=4"])]:
        assert toy_run([*argv, *extra, f"out={out / name}"]) == 0
    assert toy_run([*argv, "devices=4", "stop_after=80", f"out={out / 'moved'}"]) == 0
    assert toy_run([f"resume={out / 'moved'}", "devices=2"]) == 0
    errors = io.StringIO()
    with contextlib.redirect_stderr(errors):
        uneven = override(argv, "seeds=3", "devices=4", f"out={out / 'uneven'}")
        report["uneven_exit"] = train(uneven)
    report["uneven_error"] = errors.getvalue()
    report["uneven_wrote"] = (out / "uneven").exists()
    (out / "report.json").write_text(json.dumps(report))


if __name__ == "__main__":
    main(Path(sys.argv[1]))
