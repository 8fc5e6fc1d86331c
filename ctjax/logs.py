"""The run's CSV logs: ``train.csv`` (one row per segment and member) and ``eval.csv`` (one
row per evaluation and member), written as segments finish and flushed each time, so that a
run cut short keeps what it logged."""

from __future__ import annotations

import csv
import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np

EVAL_COLUMNS = ["step", "member", "seed", "variant", "return_mean", "return_std"]
TRAIN_COLUMNS = ["step", "member", "seed", "variant", "phase", "episodes", "train_return",
                 "nonfinite", "overflow", "eval_overflow", "diverged", "updates", "critic_loss",
                 "actor_loss", "q_mean", "alpha",
                 "alpha_loss", "entropy", "beta", "distance", "disc_loss", "eps_mean"]


NUMERIC_TRAIN_COLUMNS = [c for c in TRAIN_COLUMNS if c not in ("step", "member", "seed",
                                                              "variant", "phase", "diverged")]


class Table:
    """A CSV file written row by row and flushed per chunk; ``rows`` counts the data rows.
    Processes other than the first of a multi-host run count rows without writing."""

    def __init__(self, path: Path, columns: list[str], keep_rows: int | None = None,
                 enabled: bool = True):
        self.rows, self._file = keep_rows or 0, None
        if not enabled:
            return
        kept = []
        if keep_rows is not None:  # resuming: drop the rows written after the checkpoint
            with path.open(newline="") as file:
                kept = [row for row in csv.reader(file) if row != columns][:keep_rows]
        self._file = path.open("w", newline="")
        csv.writer(self._file).writerows([columns, *kept])
        self._file.flush()
        self._writer = csv.DictWriter(self._file, columns, restval="", extrasaction="ignore")
        self.rows = len(kept)

    def write(self, rows: list[dict]) -> None:
        if self._file is not None:
            self._writer.writerows(rows)
            self._file.flush()
        self.rows += len(rows)

    def close(self) -> None:
        if self._file is not None:
            self._file.close()


def scalar(value) -> float | int:
    value = np.asarray(value).item()
    return round(value, 6) if isinstance(value, float) else value


def log_segment(train_log: Table, eval_log: Table, who: list[dict], phase: str, end: int,
                metrics: dict) -> tuple[list[dict], list[dict]]:
    """Writes the rows of one segment ending at step ``end``, from its fetched ``metrics``
    (each [members, ...]; ``who`` names the members), and returns them: ``(train rows,
    evaluation rows)``, the second empty for a segment without an evaluation."""
    train_rows = [{**w, "phase": phase, **{k: scalar(v[i]) for k, v in metrics.items()
                                           if k != "eval_returns"}} for i, w in enumerate(who)]
    train_log.write(train_rows)
    eval_rows = []
    if "eval_returns" in metrics:
        returns = np.asarray(metrics["eval_returns"])
        eval_rows = [{"step": end, **w, "return_mean": scalar(returns[i].mean()),
                      "return_std": scalar(returns[i].std())} for i, w in enumerate(who)]
        eval_log.write(eval_rows)
    return train_rows, eval_rows


def variant_means(eval_rows: list[dict]) -> dict[str, float]:
    """Each variant's mean evaluation return over its seeds, from one evaluation's rows."""
    returns: dict[str, list[float]] = {}
    for row in eval_rows:
        returns.setdefault(row["variant"], []).append(row["return_mean"])
    return {variant: float(np.mean(values)) for variant, values in returns.items()}


@dataclass(frozen=True)
class RunLogs:
    """One study run's logs: evaluations, training rows and its config."""

    name: str
    config: dict
    evals: dict[str, dict[int, np.ndarray]]  # variant -> step -> returns [seeds]
    train: dict[str, dict[str, dict[int, np.ndarray]]]  # variant -> column -> step -> [seeds]

    @property
    def final_window(self) -> list[int]:
        steps, count = self.config["steps"], self.config["eval.final_window"]
        return [steps - i * self.config["eval.final_every"] for i in range(count)][::-1]

    def scores(self, variant: str) -> np.ndarray:
        """Each seed's mean evaluation return over the final window."""
        return np.mean([self.evals[variant][step] for step in self.final_window], axis=0)

    @property
    def finished(self) -> bool:
        return all(step in steps for steps in self.evals.values() for step in self.final_window)


def _by_step(rows: list[dict], column: str) -> dict[str, dict[int, np.ndarray]]:
    grouped: dict[str, dict[int, list]] = {}
    for row in rows:
        text = row.get(column) or ""  # a column added since the run was logged: empty
        value = float(text) if text != "" else np.nan
        grouped.setdefault(row["variant"], {}).setdefault(int(row["step"]), []).append(
            (int(row["seed"]), value))
    return {variant: {step: np.array([v for _, v in sorted(pairs)])
                      for step, pairs in steps.items()}
            for variant, steps in grouped.items()}


def load_run(run_dir: Path | str) -> RunLogs:
    """A run directory's logs as arrays: ``evals[variant][step]`` and
    ``train[variant][column][step]`` hold one value per seed, in seed order (learning
    segments only in ``train``)."""
    run_dir = Path(run_dir)
    with (run_dir / "eval.csv").open(newline="") as file:
        evals = _by_step(list(csv.DictReader(file)), "return_mean")
    with (run_dir / "train.csv").open(newline="") as file:
        learning = [row for row in csv.DictReader(file) if row["phase"] == "learn"]
    train = {}
    for column in NUMERIC_TRAIN_COLUMNS:
        for variant, steps in _by_step(learning, column).items():
            train.setdefault(variant, {})[column] = steps
    config = json.loads((run_dir / "config.json").read_text())
    return RunLogs(run_dir.name, config, evals, train)
