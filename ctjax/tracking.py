"""Experiment tracking: the run's logs as TensorBoard event files or a Weights & Biases run,
written from the runner's progress events (:func:`listener`), beside the CSV logs that stay
the record.

Per variant, both member views: the evaluation return as the mean over seeds and per seed,
and the training columns (losses, alpha, beta, distance, ...) as the mean over seeds; and the
run's member-steps/s. TensorBoard (``log.tensorboard=true``) writes one event directory per
variant under ``RUN_DIR/tensorboard/`` (tensorboardX, which Brax already brings); W&B
(``log.wandb=PROJECT``, ``pip install -e '.[wandb]'``) logs one run whose keys start with the
variant, and works offline with ``WANDB_MODE=offline``.
"""

from __future__ import annotations

import importlib.util
import re
from collections import defaultdict
from pathlib import Path
from typing import Callable

import numpy as np

from ctjax.errors import ConfigError
from ctjax.logs import NUMERIC_TRAIN_COLUMNS, variant_means

Scalars = dict[str, dict[str, float]]  # variant -> tag -> value


def scalars(train_rows: list[dict], eval_rows: list[dict], members_per_s: float | None
            ) -> Scalars:
    """One segment's rows as scalars per variant: ``eval/return`` (the mean over seeds) and
    ``eval/return/seed_K``, ``train/COLUMN`` (the mean over seeds), ``speed/member_steps_per_s``
    (under the variant ``run``)."""
    out: Scalars = defaultdict(dict)
    for variant, mean in variant_means(eval_rows).items():
        out[variant]["eval/return"] = mean
    for row in eval_rows:
        out[row["variant"]][f"eval/return/seed_{row['seed']}"] = float(row["return_mean"])
    columns = defaultdict(lambda: defaultdict(list))
    for row in train_rows:
        for column in NUMERIC_TRAIN_COLUMNS:
            value = row.get(column)
            if isinstance(value, (int, float)) and np.isfinite(value):
                columns[row["variant"]][column].append(value)
    for variant, values in columns.items():
        for column, seen in values.items():
            out[variant][f"train/{column}"] = float(np.mean(seen))
    if members_per_s is not None:
        out["run"]["speed/member_steps_per_s"] = members_per_s
    return dict(out)


def _directory_name(variant: str) -> str:
    """A variant label as a directory name: ``sac_ct[ct.beta=0.3]`` -> ``sac_ct-ct.beta=0.3``."""
    return re.sub(r"[^A-Za-z0-9_.=-]+", "-", variant).strip("-")


class TensorBoard:
    """One tensorboardX writer per variant under ``root``."""

    def __init__(self, root: Path):
        from tensorboardX import SummaryWriter

        self.root, self.make, self.writers = root, SummaryWriter, {}

    def write(self, step: int, values: Scalars) -> None:
        for variant, tags in values.items():
            if variant not in self.writers:
                self.writers[variant] = self.make(str(self.root / _directory_name(variant)))
            for tag, value in tags.items():
                self.writers[variant].add_scalar(tag, value, step)
            self.writers[variant].flush()

    def close(self) -> None:
        for writer in self.writers.values():
            writer.close()


def require(wandb_project: str | None, find_spec=importlib.util.find_spec) -> None:
    """Raises ConfigError, before a run writes anything, where W&B is asked for and missing
    (``find_spec("wandb")`` finds no package)."""
    if wandb_project and find_spec("wandb") is None:
        raise ConfigError(f"log.wandb={wandb_project!r} needs the wandb package; allowed: pip "
                          "install -e '.[wandb]', or no log.wandb")


class WandB:
    """One W&B run in ``project``, its files under ``out``; ``module`` is ``wandb`` (or a
    stand-in with its ``init``)."""

    def __init__(self, project: str, out: Path, config: dict, module=None):
        if module is None:
            import wandb as module
        self.run = module.init(project=project, dir=str(out), name=out.name, config=config)

    def write(self, step: int, values: Scalars) -> None:
        self.run.log({f"{variant}/{tag}": value for variant, tags in values.items()
                      for tag, value in tags.items()}, step=step)

    def close(self) -> None:
        self.run.finish()


def listener(trackers: list) -> Callable[[int, dict], None]:
    """A progress callback (:func:`ctjax.runner.run`) that writes each segment's rows to
    ``trackers`` and closes them when the run ends."""
    def progress(step: int, info: dict) -> None:
        if info.get("event") == "segment":
            seconds = info.get("seconds")
            speed = info["members"] * info["length"] / seconds if seconds else None
            values = scalars(info["train_rows"], info["eval_rows"],
                             speed if info["phase"] == "learn" else None)
            for tracker in trackers:
                tracker.write(step, values)
        elif info.get("event") == "end":
            for tracker in trackers:
                tracker.close()
    return progress
