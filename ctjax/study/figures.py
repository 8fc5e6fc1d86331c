"""The study's figures, drawn from :class:`ctjax.logs.RunLogs`: evaluation curves with 95%
bootstrap CI bands (the paper's Figs 3-4), the ablations beside SAC and SAC+c.t. (Figs 2, 5,
6), and beta and the distance over training. Needs matplotlib (``pip install -e '.[report]'``).
"""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from scipy import stats  # noqa: E402

from ctjax.logs import RunLogs  # noqa: E402
from ctjax.study import plan as study  # noqa: E402
from ctjax.study.report import SEED  # noqa: E402

CURVE_RESAMPLES = 2000
ABLATION_COLORS = ("tab:orange", "tab:green", "tab:red")


def band(values: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Mean and 95% bootstrap CI of the mean per column of ``values`` [seeds, steps]."""
    mean = values.mean(axis=0)
    if values.shape[0] < 2:
        return mean, mean, mean
    result = stats.bootstrap((values,), np.mean, axis=0, n_resamples=CURVE_RESAMPLES,
                             method="percentile", random_state=SEED)
    low, high = result.confidence_interval
    return mean, np.nan_to_num(low, nan=mean), np.nan_to_num(high, nan=mean)


def curve(ax, logs: RunLogs, variant: str, label: str | None = None, **style) -> None:
    steps = sorted(logs.evals[variant])
    values = np.stack([logs.evals[variant][s] for s in steps], axis=1)
    mean, low, high = band(values)
    x = np.asarray(steps) / 1000
    (line,) = ax.plot(x, mean, label=label or variant, **style)
    ax.fill_between(x, low, high, color=line.get_color(), alpha=0.2, linewidth=0)


def learning_curves(runs: dict[str, RunLogs], learner: str, path: Path,
                    family: str = "") -> None:
    """One panel per env: the base learner and its c.t. variant (Figs 3-4), for the task
    family whose runs' names start with ``family``."""
    fig, axes = plt.subplots(1, len(study.ENVS), figsize=(4 * len(study.ENVS), 3.2))
    for ax, env in zip(axes, study.ENVS):
        logs = runs.get(f"{family}{env}-{learner}")
        ax.set_title(study.title(family, env))
        ax.set_xlabel("env steps (thousands)")
        if logs is None:
            ax.text(0.5, 0.5, "not run", ha="center", va="center", transform=ax.transAxes)
            continue
        for algo in (study.BASE[learner], study.MAIN[learner]):
            curve(ax, logs, algo, study.NAMES[algo])
        ax.legend(fontsize=8)
    axes[0].set_ylabel("evaluation return")
    _save(fig, path)


def ablation_curves(runs: dict[str, RunLogs], path: Path, family: str = "") -> None:
    """Rows: the envs of the task family ``family`` with a SAC run; columns: the ablation
    figures whose variants one of those runs holds, each beside SAC and SAC+c.t. (m = 0.1)."""
    envs = [env for env in study.ENVS if f"{family}{env}-sac" in runs] or ["none"]
    held = {v for env in envs if f"{family}{env}-sac" in runs
            for v in runs[f"{family}{env}-sac"].evals}
    figures = {title: variants for title, variants in study.ABLATIONS.items()
               if held.intersection(variants)} or study.ABLATIONS
    fig, axes = plt.subplots(len(envs), len(figures), squeeze=False,
                             figsize=(4.5 * len(figures), 3.2 * len(envs)))
    for row, env in zip(axes, envs):
        logs = runs.get(f"{family}{env}-sac")
        for ax, (title, variants) in zip(row, figures.items()):
            ax.set_title(f"{study.title(family, env)}: {title}")
            if logs is None or not set(variants) <= set(logs.evals):
                ax.text(0.5, 0.5, "not run", ha="center", va="center", transform=ax.transAxes)
                continue
            curve(ax, logs, "sac", "SAC", color="black")
            curve(ax, logs, "sac_ct", "SAC+c.t. (m=0.1)", color="tab:blue")
            for variant, color in zip(variants, ABLATION_COLORS):
                curve(ax, logs, variant, variant.removeprefix("sac_ct"), color=color)
            ax.legend(fontsize=7)
            ax.set_xlabel("env steps (thousands)")
        row[0].set_ylabel("evaluation return")
    _save(fig, path)


def temperature_curves(runs: dict[str, RunLogs], path: Path, family: str = "") -> None:
    """Beta (top) and the mean distance (bottom) over training per run of the task family
    ``family`` and tuned variant, the mean over seeds."""
    names = list(study.with_prefix(runs, family)) or ["none"]
    fig, axes = plt.subplots(2, len(names), squeeze=False, figsize=(4.5 * len(names), 6))
    for column, name in enumerate(names):
        logs = runs.get(name)
        for row, key in enumerate(("beta", "distance")):
            ax = axes[row][column]
            ax.set_title(f"{name}: {key}")
            if logs is None:
                continue
            for variant in study.TUNED:
                if variant in logs.train:
                    series = logs.train[variant][key]
                    steps = sorted(series)
                    ax.plot(np.asarray(steps) / 1000, [series[s].mean() for s in steps],
                            label=variant)
            if key == "beta":
                ax.set_ylim(0, 1.05)
            if key == "distance":
                for tolerance in (0.05, 0.1, 0.15):
                    ax.axhline(tolerance, color="grey", linestyle=":", linewidth=0.8)
                ax.set_yscale("log")
            ax.set_xlabel("env steps (thousands)")
            ax.legend(fontsize=7)
    _save(fig, path)


def draw_all(runs: dict[str, RunLogs], to: Path) -> None:
    """Every figure; those of a task family other than the first, or of another protocol, only
    once it has runs (``curves-gym-sac.png``, ``ablations-gym.png``, ``beta-gym.png``,
    ``curves-authors-sac.png``, ``beta-authors.png``)."""
    for family in study.families(runs):
        for learner in study.LEARNERS:
            learning_curves(runs, learner, to / f"curves-{family}{learner}.png", family)
        suffix = f"-{family.rstrip('-')}" if family else ""
        ablation_curves(runs, to / f"ablations{suffix}.png", family)
        temperature_curves(runs, to / f"beta{suffix}.png", family)
    for protocol in list(study.PROTOCOLS)[1:]:
        for family in study.families(runs, protocol):
            for learner in study.LEARNERS:
                learning_curves(runs, learner, to / f"curves-{protocol}{family}{learner}.png",
                                protocol + family)
            temperature_curves(runs, to / f"beta-{(protocol + family).rstrip('-')}.png",
                               protocol + family)


def _save(fig, path: Path) -> None:
    fig.tight_layout()
    fig.savefig(path, dpi=110, metadata={"Software": None})
    plt.close(fig)
