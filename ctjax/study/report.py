"""The study's report, built from the runs' logs alone: Table I beside the paper's, the c.t.
effect with its uncertainty, the ablations, and beta over training.

A seed's score is the mean of its evaluations in the run's final window (``eval.final_window``
evaluations ``eval.final_every`` steps apart, ending at the last step). Per variant the table
gives the mean and std over seeds (the paper's format) and the interquartile mean (IQM) with a
95% bootstrap CI. The c.t. effect is the difference of means, c.t. minus base, with a 95%
bootstrap CI that resamples each variant's seeds apart (a stratified bootstrap), and the
probability of improvement, P(a c.t. seed scores above a base seed), ties counting half. Every
bootstrap uses ``scipy.stats.bootstrap`` with a fixed seed, so the report is the same bytes
from the same logs. ``python -m ctjax.reproduce report DIR`` writes :func:`markdown` and the
figures of :mod:`ctjax.study.figures`.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
from scipy import stats

from ctjax.logs import RunLogs, load_run
from ctjax.study import plan as study
from ctjax.study.plan import NAMES, TUNED

CONFIDENCE = 0.95
RESAMPLES = 10_000
SEED = 0
# Table I of the paper: mean and std over four runs at 200k steps (Gym v2 tasks).
PAPER = {
    ("cheetah", "td3"): (2509, 2152), ("cheetah", "td3_ct"): (3880, 3452),
    ("cheetah", "sac"): (5512, 616), ("cheetah", "sac_ct"): (8218, 440),
    ("walker", "td3"): (1681, 1365), ("walker", "td3_ct"): (2171, 1751),
    ("walker", "sac"): (1415, 401), ("walker", "sac_ct"): (2688, 860),
    ("hopper", "td3"): (725, 1248), ("hopper", "td3_ct"): (1817, 739),
    ("hopper", "sac"): (1415, 692), ("hopper", "sac_ct"): (2821, 1179),
    ("ant", "td3"): (738, 2165), ("ant", "td3_ct"): (1232, 685),
    ("ant", "sac"): (1029, 322), ("ant", "sac_ct"): (2767, 731),
}


def load_study(directory: Path) -> dict[str, RunLogs]:
    """Every finished run of the study under ``directory``, by name (``hopper-sac``,
    ``gym-hopper-sac``, ``authors-hopper-sac``)."""
    found = {}
    for name in study.run_names():
        run_dir = directory / name
        if (run_dir / "eval.csv").is_file() and (run_dir / "config.json").is_file():
            logs = load_run(run_dir)
            if logs.finished:
                found[logs.name] = logs
    return found


def iqm(x: np.ndarray, axis: int = -1) -> np.ndarray:
    """The interquartile mean: the mean of the middle 50% (``scipy.stats.trim_mean``)."""
    return stats.trim_mean(x, 0.25, axis=axis)


def iqm_ci(x: np.ndarray) -> tuple[float, float]:
    result = stats.bootstrap((x,), iqm, confidence_level=CONFIDENCE, n_resamples=RESAMPLES,
                             method="percentile", random_state=SEED)
    return float(result.confidence_interval.low), float(result.confidence_interval.high)


def mean_difference_ci(a: np.ndarray, b: np.ndarray) -> tuple[float, float]:
    """95% CI of ``mean(a) - mean(b)``, each sample resampled on its own."""
    statistic = lambda x, y, axis=-1: np.mean(x, axis=axis) - np.mean(y, axis=axis)
    result = stats.bootstrap((a, b), statistic, confidence_level=CONFIDENCE,
                             n_resamples=RESAMPLES, method="percentile", random_state=SEED)
    return float(result.confidence_interval.low), float(result.confidence_interval.high)


def difference_of_effects_ci(treated: np.ndarray, base: np.ndarray, other_treated: np.ndarray,
                             other_base: np.ndarray) -> tuple[float, float]:
    """95% CI of ``(mean(treated) - mean(base)) - (mean(other_treated) - mean(other_base))``:
    how much one setting changes an effect, each of the four samples resampled on its own."""
    statistic = lambda a, b, c, d, axis=-1: ((np.mean(a, axis=axis) - np.mean(b, axis=axis))
                                             - (np.mean(c, axis=axis) - np.mean(d, axis=axis)))
    result = stats.bootstrap((treated, base, other_treated, other_base), statistic,
                             confidence_level=CONFIDENCE, n_resamples=RESAMPLES,
                             method="percentile", random_state=SEED)
    return float(result.confidence_interval.low), float(result.confidence_interval.high)


def probability_of_improvement(a: np.ndarray, b: np.ndarray) -> float:
    """P(a seed of ``a`` scores above a seed of ``b``), ties counting half: the Mann-Whitney U
    of ``a`` over the number of pairs."""
    return float(stats.mannwhitneyu(a, b).statistic / (len(a) * len(b)))


def verdict(low: float, high: float, paper_difference: float) -> str:
    """``reproduced`` if the CI excludes 0 on the paper's side, ``reversed`` if on the other,
    else ``not shown``."""
    if low > 0 or high < 0:
        return "reproduced" if (low > 0) == (paper_difference > 0) else "reversed"
    return "not shown"


@dataclass(frozen=True)
class Effect:
    env: str
    learner: str
    base: str
    treated: str
    difference: float
    low: float
    high: float
    improvement: float
    paper_difference: float

    @property
    def verdict(self) -> str:
        return verdict(self.low, self.high, self.paper_difference)

    @property
    def paper_inside(self) -> bool:
        return self.low <= self.paper_difference <= self.high

    @property
    def cell(self) -> str:
        return difference_cell(self.difference, self.low, self.high)


def difference_cell(difference: float, low: float, high: float) -> str:
    """A difference with its CI: ``+42 [-721, +788]``."""
    return f"{difference:+.0f} [{low:+.0f}, {high:+.0f}]"


def _effect_cells(a: np.ndarray, b: np.ndarray, c: np.ndarray, d: np.ndarray
                  ) -> tuple[str, str, str]:
    """The cells of the effects ``a - b`` and ``c - d`` (differences of means) and of the
    first minus the second, each with its 95% CI."""
    return (difference_cell(a.mean() - b.mean(), *mean_difference_ci(a, b)),
            difference_cell(c.mean() - d.mean(), *mean_difference_ci(c, d)),
            difference_cell((a.mean() - b.mean()) - (c.mean() - d.mean()),
                             *difference_of_effects_ci(a, b, c, d)))


def effect(logs: RunLogs, env: str, learner: str, treated: str, base: str) -> Effect:
    a, b = logs.scores(treated), logs.scores(base)
    low, high = mean_difference_ci(a, b)
    main = study.MAIN[learner]
    paper = PAPER[(env, main)][0] - PAPER[(env, study.BASE[learner])][0]
    return Effect(env, learner, base, treated, float(a.mean() - b.mean()), low, high,
                  probability_of_improvement(a, b), paper if treated == main else np.nan)


def _cell(x: np.ndarray) -> str:
    return f"{x.mean():.0f} ± {x.std(ddof=1):.0f}"


def _iqm_cell(x: np.ndarray) -> str:
    low, high = iqm_ci(x)
    return f"{iqm(x):.0f} [{low:.0f}, {high:.0f}]"


def table1(runs: dict[str, RunLogs], family: str = "") -> str:
    """Table I as Markdown: ours (mean ± std over seeds, and the IQM with its CI) beside the
    paper's, then the c.t. effect per env and learner with its verdict; for the task family
    whose runs' names start with ``family`` (:data:`study.FAMILIES`)."""
    head = "| method | " + " | ".join(study.ENVS) + " |\n|---|" + "---|" * len(study.ENVS)
    lines = ["### Final score: mean ± std over seeds (the paper's in brackets)", "", head]
    iqm_lines = ["### Final score: IQM [95% bootstrap CI]", "", head]
    seeds = sorted({len(logs.scores(v)) for logs in runs.values() for v in logs.evals})
    for learner in ("td3", "sac"):
        for algo in (study.BASE[learner], study.MAIN[learner]):
            cells, iqm_cells = [], []
            for env in study.ENVS:
                logs = runs.get(f"{family}{env}-{learner}")
                mean, std = PAPER[(env, algo)]
                if logs is None:
                    cells.append(f"not run ({mean} ± {std})")
                    iqm_cells.append("not run")
                else:
                    cells.append(f"{_cell(logs.scores(algo))} ({mean} ± {std})")
                    iqm_cells.append(_iqm_cell(logs.scores(algo)))
            lines.append(f"| {NAMES[algo]} | " + " | ".join(cells) + " |")
            iqm_lines.append(f"| {NAMES[algo]} | " + " | ".join(iqm_cells) + " |")
    effects = ["### The c.t. effect: c.t. minus base, difference of means", "",
               "| env | learner | ours [95% CI] | P(c.t. > base) | paper | verdict | "
               "paper's effect inside our CI |", "|---|---|---|---|---|---|---|"]
    for learner in ("sac", "td3"):
        for env in study.ENVS:
            logs = runs.get(f"{family}{env}-{learner}")
            if logs is None:
                paper = PAPER[(env, study.MAIN[learner])][0] - PAPER[(env, learner)][0]
                effects.append(f"| {env} | {NAMES[learner]} | not run | | {paper:+d} | | |")
                continue
            e = effect(logs, env, learner, study.MAIN[learner], study.BASE[learner])
            effects.append(f"| {env} | {NAMES[learner]} | {e.cell} | {e.improvement:.2f} | "
                           f"{e.paper_difference:+.0f} | {e.verdict} | "
                           f"{'yes' if e.paper_inside else 'no'} |")
    seeds_text = ", ".join(str(s) for s in seeds) or "no"
    note = (f"Seeds per variant: {seeds_text} (the paper: 4). A seed's score is the mean of its "
            "evaluations in the final window; the verdict is *reproduced* where the CI "
            "excludes 0 on the paper's side, *reversed* where it excludes 0 on the other, "
            "*not shown* where it holds 0.")
    return "\n".join(lines + [""] + iqm_lines + [""] + effects + ["", note]) + "\n"


LEARNING_STEPS = (25_000, 50_000, 100_000, 150_000)


def during_learning(runs: dict[str, RunLogs], family: str = "") -> str:
    """The c.t. effect at a few points of training, one evaluation each: the paper claims
    sample efficiency, which can show early and be gone by the final score."""
    out = ["### The c.t. effect during learning: c.t. minus base at one evaluation [95% CI]", "",
           "| env | learner | " + " | ".join(f"{s // 1000}k" for s in LEARNING_STEPS) + " |",
           "|---|---|" + "---|" * len(LEARNING_STEPS)]
    for learner in ("sac", "td3"):
        for env in study.ENVS:
            logs = runs.get(f"{family}{env}-{learner}")
            if logs is None:
                continue
            treated, base = logs.evals[study.MAIN[learner]], logs.evals[study.BASE[learner]]
            cells = []
            for step in LEARNING_STEPS:
                if step not in treated or step not in base:
                    cells.append("not evaluated")
                    continue
                a, b = treated[step], base[step]
                cells.append(difference_cell(a.mean() - b.mean(), *mean_difference_ci(a, b)))
            out.append(f"| {env} | {NAMES[learner]} | " + " | ".join(cells) + " |")
    note = ("Each cell compares the seeds' returns at that step alone, so the CIs are wider "
            "than the final score's and are not corrected for looking at several steps.")
    return "\n".join(out + ["", note]) + "\n"


def ablations(runs: dict[str, RunLogs], family: str = "") -> str:
    """Each SAC variant that ran: its score and its difference from SAC+c.t. (m = 0.1), per
    env."""
    out = ["### Ablations (SAC): mean ± std over seeds; difference from SAC+c.t. [95% CI]", "",
           "| env | variant | score | IQM [95% CI] | minus SAC+c.t. [95% CI] | P(variant > "
           "SAC+c.t.) |", "|---|---|---|---|---|---|"]
    for env in study.ENVS:
        logs = runs.get(f"{family}{env}-sac")
        if logs is None:
            out.append(f"| {env} | not run | | | | |")
            continue
        for variant in (v for v in study.VARIANTS["sac"] if v in logs.evals):
            x = logs.scores(variant)
            row = f"| {env} | {variant} | {_cell(x)} | {_iqm_cell(x)} |"
            if variant == "sac_ct":
                out.append(row + " | |")
                continue
            e = effect(logs, env, "sac", variant, "sac_ct")
            out.append(row + f" {e.cell} | {e.improvement:.2f} |")
    return "\n".join(out) + "\n"


def temperature(runs: dict[str, RunLogs], family: str = "") -> str:
    """Per run of the task family ``family`` and tuned variant: the lowest beta any seed had,
    beta and the distance at the end, and whether beta stayed at 1 throughout (the chunk means
    of ``train.csv``)."""
    out = ["### beta and the distance (chunk means over training, all seeds)", "",
           "| run | variant | lowest beta | beta at the end (mean) | distance at the end "
           "(mean) | largest distance | beta at 1 throughout |", "|---|---|---|---|---|---|---|"]
    for name, logs in study.with_prefix(runs, family).items():
        for variant in TUNED:
            if variant not in logs.train:
                continue
            beta, distance = logs.train[variant]["beta"], logs.train[variant]["distance"]
            last = max(beta)
            lowest = min(float(np.min(v)) for v in beta.values())
            largest = max(float(np.max(v)) for v in distance.values())
            out.append(f"| {name} | {variant} | {lowest:.3f} | {beta[last].mean():.3f} | "
                       f"{distance[last].mean():.4f} | {largest:.4f} | "
                       f"{'yes' if lowest >= 1.0 else 'no'} |")
    return "\n".join(out) + "\n"


def largest_distance(logs: RunLogs, variant: str) -> float:
    """The largest chunk mean of Eq. 3's distance that any seed of ``variant`` logged."""
    return max(float(np.max(v)) for v in logs.train[variant]["distance"].values())


def effect_changes(runs: dict[str, RunLogs], pairs: list[tuple[str, str, str]], title: str,
                   columns: tuple[str, str], note: str) -> str:
    """Per env and learner of each ``(first, second, shown)`` pair of name prefixes (and the
    task family ``shown`` before the env's name) with both runs:
    the c.t. effect in each, and the difference of the two effects with its 95% CI, with the
    largest distance of Eq. 3 in each; ``columns`` names the first and the second."""
    one_title, two_title = columns
    out = [f"### {title}", "",
           f"| env | learner | effect, {one_title} [95% CI] | effect, {two_title} [95% CI] | "
           f"{two_title} minus {one_title} [95% CI] | largest distance, {one_title} | "
           f"largest distance, {two_title} |", "|---|---|---|---|---|---|---|"]
    for first, second, shown in pairs:
        for learner in ("sac", "td3"):
            treated, base = study.MAIN[learner], study.BASE[learner]
            for env in study.ENVS:
                one, two = runs.get(f"{first}{env}-{learner}"), runs.get(f"{second}{env}-{learner}")
                if one is None or two is None:
                    continue
                second_effect, first_effect, change = _effect_cells(
                    *(logs.scores(v) for logs in (two, one) for v in (treated, base)))
                out.append(f"| {shown.replace('-', '/')}{env} | {NAMES[learner]} | "
                           f"{first_effect} | {second_effect} | {change} | "
                           f"{largest_distance(one, treated):.4f} | "
                           f"{largest_distance(two, treated):.4f} |")
    return "\n".join(out + ["", note]) + "\n"


def family_comparison(runs: dict[str, RunLogs], family: str) -> str:
    """The c.t. effect on the first task family and on ``family``, per env and learner run on
    both, and the change between them: does the task family change what c.t. does?"""
    first = study.families(runs)[0]
    note = (f"First: {study.FAMILIES[first]}; second: {study.FAMILIES[family]}. The change's "
            "CI resamples the four groups of seeds apart; m = 0.1 is the distance c.t. tunes "
            "beta toward.")
    return effect_changes(runs, [(first, family, "")], f"The c.t. effect on "
                          f"{study.FAMILIES[first]} and on {study.FAMILIES[family]}",
                          ("first", "second"), note)


def protocol_factor(runs: dict[str, RunLogs], protocol: str) -> str:
    """The c.t. effect under ctjax's protocol and under ``protocol``, per task family, env and
    learner run under both, and the change between them: does the protocol change what c.t.
    does?"""
    families = study.families(runs, protocol)
    note = ("Under ctjax's protocol: 5,000 random steps, then one update per env step, 2 hidden "
            f"layers; under {study.PROTOCOLS[protocol]}: `protocol={protocol.rstrip('-')}` "
            "(ctjax.config). The change's CI resamples the four groups of seeds apart.")
    return effect_changes(runs, [(family, protocol + family, family) for family in families],
                          f"The c.t. effect under ctjax's protocol and under "
                          f"{study.PROTOCOLS[protocol]}", ("ctjax", protocol.rstrip("-")),
                          note)


def shorter_runs(shorter: dict[str, RunLogs], runs: dict[str, RunLogs]) -> str:
    """Runs that stopped short of the protocol's :data:`study.STEPS` (a program that one GPU
    window does not hold), never in Table I: the c.t. effect at a run's last step beside that
    of its :func:`study.counterpart` at that step, the run that differs from it in one factor."""
    out = [f"## Runs shorter than the protocol's {study.STEPS // 1000}k steps", "",
           "| run | steps | effect [95% CI] | against | its effect at that step [95% CI] "
           "| change [95% CI] |", "|---|---|---|---|---|---|"]
    for name, logs in shorter.items():
        learner = name.rsplit("-", 1)[1]
        step, treated, base = logs.config["steps"], study.MAIN[learner], study.BASE[learner]
        a, b = logs.evals[treated][step], logs.evals[base][step]
        own = difference_cell(a.mean() - b.mean(), *mean_difference_ci(a, b))
        against = study.counterpart(name)
        other = runs.get(against) if against else None
        if other is None or step not in other.evals[treated]:
            out.append(f"| {name} | {step} | {own} | {against or ''} | "
                       f"{'not run' if against else ''} | |")
            continue
        _, theirs, change = _effect_cells(a, b, other.evals[treated][step],
                                          other.evals[base][step])
        out.append(f"| {name} | {step} | {own} | {against} | {theirs} | {change} |")
    note = ("Each effect compares the seeds' returns at that one evaluation, not a final "
            "window's mean. A run is set against the same family under ctjax's protocol where "
            f"it ran under another, else against {study.FAMILIES['']} under the same protocol.")
    return "\n".join(out + ["", note]) + "\n"


def split_by_length(runs: dict[str, RunLogs]) -> tuple[dict[str, RunLogs], dict[str, RunLogs]]:
    """``runs`` as those of the protocol's :data:`study.STEPS`, which Table I holds, and those
    that stopped short of it."""
    shorter = {name: logs for name, logs in runs.items() if logs.config["steps"] < study.STEPS}
    return {name: logs for name, logs in runs.items() if name not in shorter}, shorter


def markdown(runs: dict[str, RunLogs]) -> str:
    """The report's ``table1.md``: Table I, the effects, the effect during learning, the
    ablations and beta, then the same tables for every other task family that has runs; runs
    shorter than the protocol's steps have a section of their own, last."""
    listed = ", ".join(runs)
    runs, shorter = split_by_length(runs)
    parts = [f"# The study's report\n\nGenerated by `python -m ctjax.reproduce report` "
             f"from the runs' logs. Finished runs: {listed}.\n", table1(runs),
             during_learning(runs), ablations(runs), temperature(runs)]
    for family in study.families(runs)[1:]:
        parts += [f"## {study.FAMILIES[family]}\n", table1(runs, family),
                  during_learning(runs, family), ablations(runs, family),
                  temperature(runs, family), family_comparison(runs, family)]
    for protocol in list(study.PROTOCOLS)[1:]:
        for family in study.families(runs, protocol):
            parts += [f"## {study.FAMILIES[family]}, under {study.PROTOCOLS[protocol]}\n",
                      table1(runs, protocol + family), during_learning(runs, protocol + family),
                      temperature(runs, protocol + family)]
        if study.families(runs, protocol):
            parts.append(protocol_factor(runs, protocol))
    if shorter:
        parts.append(shorter_runs(shorter, runs))
    return "\n".join(parts)
