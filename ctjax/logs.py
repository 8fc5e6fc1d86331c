"""The run's CSV logs: ``train.csv`` (one row per segment and member) and ``eval.csv`` (one
row per evaluation and member), written as segments finish and flushed each time, so that a
run cut short keeps what it logged (DESIGN §4)."""

from __future__ import annotations

import csv
from pathlib import Path

import numpy as np
from tqdm import tqdm

EVAL_COLUMNS = ["step", "member", "seed", "variant", "return_mean", "return_std"]
TRAIN_COLUMNS = ["step", "member", "seed", "variant", "phase", "episodes", "train_return",
                 "nonfinite", "diverged", "critic_loss", "actor_loss", "q_mean", "alpha",
                 "alpha_loss", "entropy", "beta", "distance", "disc_loss", "eps_mean"]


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


def log_segment(bar: tqdm, train_log: Table, eval_log: Table, who: list[dict], phase: str,
                length: int, end: int, metrics: dict) -> None:
    """The rows of one segment of ``length`` env steps ending at step ``end``, from its
    fetched ``metrics`` (each [members, ...]; ``who`` names the members), and its progress."""
    train_log.write([{**w, "phase": phase, **{k: scalar(v[i]) for k, v in metrics.items()
                                              if k != "eval_returns"}}
                     for i, w in enumerate(who)])
    if "eval_returns" in metrics:
        returns = np.asarray(metrics["eval_returns"])
        eval_log.write([{"step": end, **w, "return_mean": scalar(returns[i].mean()),
                         "return_std": scalar(returns[i].std())}
                        for i, w in enumerate(who)])
        bar.set_postfix(eval_return=f"{returns.mean():.1f}")
    bar.update(len(who) * length)
