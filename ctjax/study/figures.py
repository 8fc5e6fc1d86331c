"""The study's figures, drawn from :class:`ctjax.logs.RunLogs`: evaluation curves with 95%
bootstrap CI bands (the paper's Figs 3-4), the ablations beside SAC and SAC+c.t. (Figs 2, 5,
6), and beta and the distance over training. Panels of a column's half width in grids, a
variant in one colour in every figure, one legend per figure, a line above the panels that says
the seeds and what lines and bands are, and a note in a panel's title where lines coincide.
Needs matplotlib (``pip install -e '.[report]'``).
"""

from __future__ import annotations

import textwrap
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
PANEL = (3.4, 2.6)  # inches a panel takes: a paper's column holds two side by side
STYLE = {"font.size": 9, "axes.titlesize": 9, "legend.fontsize": 8}
# One colour per variant in every figure: the base learner blue, its c.t. variant orange, and
# each ablation its own; TD3's lines are dashed where they share a panel with SAC's.
COLORS = {"sac": "tab:blue", "td3": "tab:blue", "sac_ct": "tab:orange", "td3_ct": "tab:orange",
          "sac_ct[ct.tolerance=0.05]": "tab:green", "sac_ct[ct.tolerance=0.15]": "tab:red",
          "sac_ct[ct.pairs=random]": "tab:purple", "sac_ct[ct.ratio=uniform]": "tab:brown",
          "sac_ct[ct.tune_beta=false ct.beta=0.3]": "tab:pink",
          "sac_ct[ct.tune_beta=false ct.beta=0.5]": "tab:olive",
          "sac_ct[ct.tune_beta=false ct.beta=0.7]": "tab:cyan"}
CURVES_NOTE = "lines: the mean evaluation return; bands: its 95% bootstrap CI over seeds"


def band(values: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Mean and 95% bootstrap CI of the mean per column of ``values`` [seeds, steps]."""
    mean = values.mean(axis=0)
    if values.shape[0] < 2:
        return mean, mean, mean
    result = stats.bootstrap((values,), np.mean, axis=0, n_resamples=CURVE_RESAMPLES,
                             method="percentile", random_state=SEED)
    low, high = result.confidence_interval
    return mean, np.nan_to_num(low, nan=mean), np.nan_to_num(high, nan=mean)


def curve(ax, logs: RunLogs, variant: str) -> int:
    """The mean evaluation curve of ``variant`` and its band; returns its seed count."""
    steps = sorted(logs.evals[variant])
    values = np.stack([logs.evals[variant][s] for s in steps], axis=1)
    mean, low, high = band(values)
    x = np.asarray(steps) / 1000
    color = COLORS.get(variant)
    ax.plot(x, mean, label=study.NAMES.get(variant, variant), color=color)
    ax.fill_between(x, low, high, color=color, alpha=0.2, linewidth=0)
    return values.shape[0]


def same_as(series: dict[str, dict[int, np.ndarray]]) -> dict[str, str]:
    """Each variant whose logged values equal an earlier one's (``{later: earlier}``): its line
    lies under the other's, so a figure names it."""
    out, seen = {}, []
    for variant, values in series.items():
        for earlier in seen:
            other = series[earlier]
            if values.keys() == other.keys() and all(np.array_equal(values[s], other[s])
                                                     for s in values):
                out[variant] = earlier
                break
        else:
            seen.append(variant)
    return out


def _short(variant: str) -> str:
    return study.NAMES.get(variant, variant).removeprefix("SAC+c.t., ")


def _title(ax, text: str, hidden: dict[str, str], shown: int) -> None:
    """The panel's title, and below it which of its ``shown`` lines lie under another's."""
    if hidden and len(hidden) == shown - 1:
        notes = ["all lines coincide"]
    else:
        notes = [f"{', '.join(_short(v) for v in hidden if hidden[v] == under)} under "
                 f"{_short(under)}" for under in dict.fromkeys(hidden.values())]
    ax.set_title("\n".join([text, *(textwrap.fill(f"({note})", 48) for note in notes)]))


def _grid(rows: int, columns: int):
    # at least two panels wide: one panel's width cannot hold the note above it or the legend
    fig, axes = plt.subplots(rows, columns, squeeze=False,
                             figsize=(PANEL[0] * max(columns, 2), PANEL[1] * rows + 0.8))
    return fig, axes


def _not_run(ax) -> None:
    ax.text(0.5, 0.5, "not run", ha="center", va="center", transform=ax.transAxes)
    ax.set_xticks([])
    ax.set_yticks([])


def _finish(fig, axes, note: str, path: Path) -> None:
    """One legend for the figure (a variant has one colour in every panel), the note on what
    the lines and bands are above the panels, and the file."""
    handles = {}
    for ax in axes.flat:
        for handle, label in zip(*ax.get_legend_handles_labels()):
            handles.setdefault(label, handle)
    inches = fig.get_size_inches()[1]
    if handles:
        fig.legend(handles.values(), handles.keys(), loc="lower center", frameon=False,
                   ncol=min(len(handles), 3))
    fig.suptitle(note, fontsize=8)
    legend_rows = -(-len(handles) // 3)
    fig.tight_layout(rect=(0, (0.1 + 0.2 * legend_rows) / inches, 1, 1 - 0.3 / inches))
    fig.savefig(path, dpi=110, metadata={"Software": None})
    plt.close(fig)


def _seeds(counts: list[int]) -> str:
    low, high = min(counts, default=0), max(counts, default=0)
    return f"{low} seeds per variant" if low == high else f"{low}-{high} seeds per variant"


def learning_curves(runs: dict[str, RunLogs], learner: str, path: Path,
                    family: str = "") -> None:
    """A 2x2 grid, one panel per env: the base learner and its c.t. variant (Figs 3-4), for
    the task family whose runs' names start with ``family``."""
    with plt.rc_context(STYLE):
        fig, axes = _grid(2, 2)
        counts = []
        for ax, env in zip(axes.flat, study.ENVS):
            logs = runs.get(f"{family}{env}-{learner}")
            ax.set_xlabel("env steps (thousands)")
            ax.set_ylabel("evaluation return")
            if logs is None:
                ax.set_title(study.title(family, env))
                _not_run(ax)
                continue
            shown = (study.BASE[learner], study.MAIN[learner])
            _title(ax, study.title(family, env), same_as({v: logs.evals[v] for v in shown}),
                   len(shown))
            counts += [curve(ax, logs, variant) for variant in shown]
        _finish(fig, axes, f"{_seeds(counts)}; {CURVES_NOTE}", path)


def ablation_curves(runs: dict[str, RunLogs], path: Path, family: str = "") -> None:
    """Rows: the envs of the task family ``family`` with a SAC run; columns: the ablation
    figures whose variants one of those runs holds, each beside SAC and SAC+c.t. (m = 0.1)."""
    envs = [env for env in study.ENVS if f"{family}{env}-sac" in runs] or ["none"]
    held = {v for env in envs if f"{family}{env}-sac" in runs
            for v in runs[f"{family}{env}-sac"].evals}
    figures = {title: variants for title, variants in study.ABLATIONS.items()
               if held.intersection(variants)} or study.ABLATIONS
    with plt.rc_context(STYLE):
        fig, axes = _grid(len(envs), len(figures))
        counts = []
        for row, env in zip(axes, envs):
            logs = runs.get(f"{family}{env}-sac")
            for ax, (title, variants) in zip(row, figures.items()):
                text = f"{study.title(family, env)}: {title}"
                if logs is None or not set(variants) <= set(logs.evals):
                    ax.set_title(text)
                    _not_run(ax)
                    continue
                shown = ("sac", "sac_ct", *variants)
                _title(ax, text, same_as({v: logs.evals[v] for v in shown}), len(shown))
                counts += [curve(ax, logs, variant) for variant in shown]
                ax.set_xlabel("env steps (thousands)")
            row[0].set_ylabel("evaluation return")
        _finish(fig, axes, f"{_seeds(counts)}; {CURVES_NOTE}", path)


def temperature_curves(runs: dict[str, RunLogs], path: Path, family: str = "") -> None:
    """Rows: the envs of the runs of the task family ``family``; columns: beta and the
    distance of Eq. 3 over training, the mean over seeds of each tuned variant (TD3's dashed),
    with the distances c.t. tunes beta toward (m) marked."""
    envs = [env for env in study.ENVS
            if any(f"{family}{env}-{learner}" in runs for learner in study.LEARNERS)] or ["none"]
    with plt.rc_context(STYLE):
        fig, axes = _grid(len(envs), 2)
        counts = []
        for row, env in zip(axes, envs):
            for ax, key in zip(row, ("beta", "distance")):
                series, styles = {}, {}
                for learner in study.LEARNERS:
                    logs = runs.get(f"{family}{env}-{learner}")
                    for variant in study.TUNED if logs else ():
                        if variant in logs.train:
                            series[variant] = logs.train[variant][key]
                            styles[variant] = "--" if learner == "td3" else "-"
                _title(ax, f"{study.title(family, env)}: {key}", same_as(series), len(series))
                for variant, values in series.items():
                    steps = sorted(values)
                    counts.append(len(values[steps[0]]))
                    ax.plot(np.asarray(steps) / 1000, [values[s].mean() for s in steps],
                            styles[variant], color=COLORS.get(variant),
                            label=study.NAMES.get(variant, variant))
                if key == "beta":
                    ax.set_ylim(0, 1.05)
                else:
                    ax.set_yscale("log")
                    mark = matplotlib.transforms.blended_transform_factory(ax.transAxes,
                                                                          ax.transData)
                    for tolerance in (0.05, 0.1, 0.15):
                        ax.axhline(tolerance, color="grey", linestyle=":", linewidth=0.8)
                        ax.text(0.99, tolerance, f"m={tolerance}", transform=mark, ha="right",
                                va="bottom", fontsize=7, color="grey")
                ax.set_xlabel("env steps (thousands)")
        _finish(fig, axes, f"{_seeds(counts)}; lines: the mean over seeds of each chunk's "
                "mean; TD3's dashed", path)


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
