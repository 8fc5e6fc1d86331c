"""Two studies of the same runs side by side: do their logs agree, and do the c.t. effect and
its verdict hold?

``python -m ctjax.reproduce compare FIRST SECOND`` takes every run that has logs in both. A
run's logs (``eval.csv``, ``train.csv``) match *bit for bit* when their cells are the same text,
*to rounding* when every number agrees within a relative :data:`RELATIVE` (the same arithmetic
in another order), and *not at all* otherwise; the largest difference of an evaluation return
is given beside. For a run that finished in both it sets the c.t. effect of each study, with its
verdict, beside the change between them with a 95% bootstrap CI: under MuJoCo Warp, whose runs
are not bitwise repeatable, the same program should keep its verdict within noise. A run that
one study stopped short (a time limit) is compared up to the last step that both logged, so a
study cut off by its GPU window still says whether it repeats the other.
"""

from __future__ import annotations

import csv
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ctjax.study import plan as study
from ctjax.study import report

RELATIVE = 1e-4
LOGS = ("eval.csv", "train.csv")


@dataclass(frozen=True)
class Agreement:
    how: str  # "bit for bit", "to rounding" or "not at all"
    largest_return_difference: float  # nan where the evaluations do not line up row by row


def _rows(path: Path) -> list[list[str]]:
    with path.open(newline="") as file:
        return list(csv.reader(file))


def _numbers(rows: list[list[str]]) -> tuple[np.ndarray, list[list[str]]]:
    """The cells that read as numbers (empty ones as nan), and the others, of equal-length
    rows."""
    numbers, words = [], []
    for row in rows:
        values, text = [], []
        for cell in row:
            try:
                values.append(float(cell) if cell else np.nan)
            except ValueError:
                values.append(np.nan)
                text.append(cell)
        numbers.append(values)
        words.append(text)
    return np.array(numbers, dtype=float), words


def _close(one: list[list[str]], two: list[list[str]]) -> bool:
    if len(one) != len(two) or any(len(a) != len(b) for a, b in zip(one, two)):
        return False
    (x, x_words), (y, y_words) = _numbers(one), _numbers(two)
    return x_words == y_words and bool(np.allclose(x, y, rtol=RELATIVE, atol=0, equal_nan=True))


def _up_to(rows: list[list[str]], step: int) -> list[list[str]]:
    """The header and the rows of ``step`` or earlier (the first column is the step)."""
    return rows[:1] + [row for row in rows[1:] if int(row[0]) <= step]


def _last_step(run_dir: Path) -> int:
    """The last step of ``run_dir``'s ``train.csv``, 0 when it has no rows."""
    rows = _rows(run_dir / "train.csv")
    return max((int(row[0]) for row in rows[1:]), default=0)


def _return_difference(one: list[list[str]], two: list[list[str]]) -> float:
    """The largest difference of ``return_mean`` between rows of the same step and member."""
    def returns(rows):
        column = rows[0].index("return_mean")
        return {(row[0], row[1]): float(row[column]) for row in rows[1:]}

    a, b = returns(one), returns(two)
    if a.keys() != b.keys():
        return float("nan")
    return max(abs(a[key] - b[key]) for key in a)


def agreement(one: Path, two: Path, up_to: int | None = None) -> Agreement:
    """How the logs of run directories ``one`` and ``two`` agree, in their rows of step
    ``up_to`` or earlier (``None``: every row)."""
    rows = {name: (_rows(one / name), _rows(two / name)) for name in LOGS}
    if up_to is not None:
        rows = {name: (_up_to(a, up_to), _up_to(b, up_to)) for name, (a, b) in rows.items()}
    if all(a == b for a, b in rows.values()):
        return Agreement("bit for bit", 0.0)
    how = "to rounding" if all(_close(*pair) for pair in rows.values()) else "not at all"
    return Agreement(how, _return_difference(*rows["eval.csv"]))


def _logged(directory: Path) -> set[str]:
    """The study's runs that have logs, finished or not."""
    return {name for name in study.run_names() if all((directory / name / log).is_file()
                                                     for log in (*LOGS, "config.json"))}


def _finished_table(first: Path, second: Path, one: dict, two: dict,
                    names: list[str]) -> list[str]:
    out = ["| run | logs | largest difference of a return | c.t. effect, first [95% CI] | "
           "verdict | c.t. effect, second [95% CI] | verdict | second minus first [95% CI] |",
           "|---|---|---|---|---|---|---|---|"]
    for name in names:
        env, learner = name.removeprefix(study.prefix(name)).rsplit("-", 1)
        treated, base = study.MAIN[learner], study.BASE[learner]
        effects = [report.effect(logs, env, learner, treated, base) for logs in (one[name],
                                                                              two[name])]
        samples = [logs.scores(v) for logs in (two[name], one[name]) for v in (treated, base)]
        change = report.difference_cell(effects[1].difference - effects[0].difference,
                                          *report.difference_of_effects_ci(*samples))
        logs = agreement(first / name, second / name)
        out.append(f"| {name} | {logs.how} | {logs.largest_return_difference:.4g} | "
                   f"{effects[0].cell} | {effects[0].verdict} | {effects[1].cell} | "
                   f"{effects[1].verdict} | {change} |")
    return out


def _unfinished_table(first: Path, second: Path, names: list[str]) -> list[str]:
    out = ["Runs that have not finished in both, their logs compared up to the last step that "
           "both logged:", "", "| run | up to step | logs | largest difference of a return |",
           "|---|---|---|---|"]
    for name in names:
        step = min(_last_step(first / name), _last_step(second / name))
        logs = agreement(first / name, second / name, up_to=step)
        out.append(f"| {name} | {step} | {logs.how} | {logs.largest_return_difference:.4g} |")
    return out


def markdown(first: Path, second: Path) -> str:
    """The comparison of the studies under ``first`` and ``second`` as Markdown. Raises
    ``ValueError`` when no run has logs in both."""
    one, two = report.load_study(first), report.load_study(second)
    in_first, in_second = _logged(first), _logged(second)
    logged = in_first & in_second
    finished = [name for name in one if name in two]
    unfinished = [name for name in study.run_names() if name in logged and name not in finished]
    if not logged:
        raise ValueError(f"compare: no run has logs in both {str(first)!r} and "
                         f"{str(second)!r}")
    out = [f"# {first} against {second}", ""]
    if finished:
        out += _finished_table(first, second, one, two, finished)
    if unfinished:
        out += [""] * bool(finished) + _unfinished_table(first, second, unfinished)
    alone = [f"only in {label}: {', '.join(sorted(runs - logged))}"
             for label, runs in (("first", in_first), ("second", in_second)) if runs - logged]
    note = (f"Logs match *to rounding* where every number of `eval.csv` and `train.csv` agrees "
            f"within a relative {RELATIVE:g}. The change's CI resamples the four groups of "
            "seeds apart." + "".join(f" Logged {text}." for text in alone))
    return "\n".join(out + ["", note]) + "\n"
