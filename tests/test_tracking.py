"""Tracking: TensorBoard event files that hold what eval.csv and train.csv hold, read back
with TensorBoard's own event reader; W&B's calls through a stand-in of its module, and a whole
run's offline W&B files."""

import csv
from pathlib import Path

import numpy as np
import pytest
from tensorboard.backend.event_processing.event_accumulator import EventAccumulator

from ctjax import ConfigError, tracking
from tests.conftest import TINY, toy_run


def read_events(directory: Path) -> dict[str, dict[int, float]]:
    """``tag -> step -> value`` of every scalar that TensorBoard finds in ``directory``."""
    reader = EventAccumulator(str(directory), size_guidance={"scalars": 0})  # 0: keep all
    reader.Reload()
    return {tag: {event.step: event.value for event in reader.Scalars(tag)}
            for tag in reader.Tags()["scalars"]}


def test_a_segment_gives_each_variant_its_seed_mean_and_each_seed_its_return():
    eval_rows = [{"variant": "sac", "seed": s, "return_mean": r} for s, r in ((0, 10.0), (1, 20.0))]
    eval_rows += [{"variant": "sac_ct", "seed": 0, "return_mean": 7.0}]
    train_rows = [{"variant": "sac", "seed": s, "beta": b, "critic_loss": np.nan, "phase": "learn"}
                  for s, b in ((0, 0.5), (1, 0.7))]
    got = tracking.scalars(train_rows, eval_rows, members_per_s=123.0)
    assert got["sac"]["eval/return"] == 15.0 and got["sac"]["eval/return/seed_1"] == 20.0
    assert got["sac_ct"] == {"eval/return": 7.0, "eval/return/seed_0": 7.0}
    assert got["sac"]["train/beta"] == pytest.approx(0.6) and "train/critic_loss" not in got["sac"]
    assert got["run"] == {"speed/member_steps_per_s": 123.0}


def test_tensorboard_event_files_hold_the_runs_evaluations_per_variant(tmp_path):
    out = tmp_path / "run"
    assert toy_run([*TINY, "sweep.algo=[sac,sac_ct]", "seeds=2", "log.tensorboard=true",
                    f"out={out}"]) == 0
    with (out / "eval.csv").open(newline="") as file:
        rows = list(csv.DictReader(file))
    for variant in ("sac", "sac_ct"):
        events = read_events(out / "tensorboard" / variant)
        mine = [r for r in rows if r["variant"] == variant]
        steps = sorted({int(r["step"]) for r in mine})
        assert sorted(events["eval/return"]) == steps
        for step in steps:
            at = [float(r["return_mean"]) for r in mine if int(r["step"]) == step]
            assert events["eval/return"][step] == pytest.approx(np.mean(at), rel=1e-5)
            assert events["eval/return/seed_1"][step] == pytest.approx(at[1], rel=1e-5)
        assert "train/critic_loss" in events
    assert "train/beta" in read_events(out / "tensorboard" / "sac_ct")
    assert read_events(out / "tensorboard" / "run")["speed/member_steps_per_s"]


class StandInWandB:
    """What ctjax calls of the ``wandb`` module, recorded."""

    def __init__(self):
        self.calls = []

    def init(self, **kwargs):
        self.calls.append(("init", kwargs))
        return self

    def log(self, values, step):
        self.calls.append(("log", step, values))

    def finish(self):
        self.calls.append(("finish",))


def test_wandb_logs_each_segment_under_the_variants_name_and_finishes(tmp_path):
    module = StandInWandB()
    listen = tracking.listener([tracking.WandB("ctjax-test", tmp_path, {"env": "hopper"},
                                               module)])
    listen(40, {"event": "segment", "phase": "learn", "length": 40, "members": 2,
                "seconds": 0.5, "train_rows": [], "eval_rows": [
                    {"variant": "sac", "seed": 0, "return_mean": 3.0}]})
    listen(40, {"event": "end"})
    (_, init), (_, step, values), finish = module.calls
    assert init["project"] == "ctjax-test" and init["config"] == {"env": "hopper"}
    assert "entity" not in init and finish == ("finish",)
    assert step == 40 and values == {"sac/eval/return": 3.0, "sac/eval/return/seed_0": 3.0,
                                     "run/speed/member_steps_per_s": 160.0}


def test_an_offline_wandb_run_holds_each_variants_curves(tiny_args, tmp_path, monkeypatch):
    monkeypatch.setenv("WANDB_MODE", "offline")
    monkeypatch.setenv("WANDB_SILENT", "true")
    assert toy_run(tiny_args("sweep.algo=[sac,sac_ct]", "log.wandb=ctjax-test")) == 0
    (history,) = (tmp_path / "run" / "wandb").glob("offline-run-*/run-*.wandb")
    logged = history.read_bytes()  # W&B's records hold the keys and the project as text
    for key in ("sac/eval/return", "sac_ct/eval/return/seed_0", "sac_ct/train/beta",
                "run/speed/member_steps_per_s", "ctjax-test"):
        assert key.encode() in logged, key


def test_wandb_without_its_package_is_a_one_line_error():
    with pytest.raises(ConfigError, match=r"log.wandb='p' needs the wandb package"):
        tracking.require("p", find_spec=lambda name: None)
    tracking.require(None, find_spec=lambda name: None)  # not asked for: nothing needed
