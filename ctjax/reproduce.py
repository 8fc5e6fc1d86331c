r"""Runs, resumes and reports the paper's study.

    python -m ctjax.reproduce table1 out=runs/paper seeds=10          # every run, or the rest
    python -m ctjax.reproduce table1 out=runs/paper envs=hopper,ant learners=sac time_limit=540
    python -m ctjax.reproduce table1 out=runs/gym envs=gym/hopper,gym/ant learners=sac
    python -m ctjax.reproduce table1 out=runs/gym envs=gym/hopper,gym/walker \
        runs=gym-hopper-sac,gym-walker-td3                             # two of the four
    python -m ctjax.reproduce table1 out=runs/paper workers=8          # 8 programs per GPU
    python -m ctjax.reproduce table1 out=runs/paper envs=hopper,ant learners=sac protocol=authors
    python -m ctjax.reproduce report runs/paper                        # no GPU needed
    python -m ctjax.reproduce compare experiments/results/paper runs/paper  # two studies

``table1`` writes ``manifest.json`` in ``out`` and runs the study's runs
(:mod:`ctjax.study.runner`), ``workers`` per GPU at once under CUDA MPS (default: as many as
the card's memory holds, up to 8; ``workers=1``: one at a time). ``gpus=N`` uses the first N
GPUs. ``runs=`` keeps some of the runs that ``envs`` and ``learners`` make, by name. Other
``key=value`` arguments are passed to every run (e.g. ``steps=2000`` for a smoke test).
``protocol=authors`` runs SAC and SAC+c.t. (TD3 and TD3+c.t.) under the authors' code's
protocol (no random warm-up, updates in bursts at episode ends, 3 hidden layers), as runs named
``authors-<env>-<learner>`` that the report compares with ctjax's. ``time_limit=S`` checkpoints
every run still going after S seconds and starts no new one, so that a lease of a few minutes
can carry the study forward; call again to continue.

``report DIR [to=DIR]`` writes the tables of :mod:`ctjax.study.report` and the figures of
:mod:`ctjax.study.figures`, from the runs' logs alone, into ``DIR/report``.

``compare FIRST SECOND [to=FILE]`` sets two studies of the same runs side by side
(:mod:`ctjax.study.compare`): whether each run's logs match bit for bit, to rounding or not at
all (up to the last step both logged, where one stopped short), and each finished run's c.t.
effect and verdict in both, with the change between them; it prints the tables, or writes them
to ``FILE``.
"""

from __future__ import annotations

import sys
from dataclasses import dataclass
from pathlib import Path

from ctjax.config import ConfigError, parse
from ctjax.overrides import parse_settings
from ctjax.settings import NON_NEGATIVE, POSITIVE, leaves, option
from ctjax.study import plan as study
from ctjax.study import mps, runner

@dataclass(frozen=True)
class StudyOptions:
    """The study command's own keys; every other ``key=value`` goes to each run."""

    out: str | None = option(None, "the study's directory (required)")
    seeds: int = option(10, "seeds per variant", POSITIVE)
    envs: str = option(",".join(study.ENVS), "a comma-separated subset of the envs")
    learners: str = option(",".join(study.LEARNERS), "a comma-separated subset of sac,td3")
    runs: str = option("", "a comma-separated subset of the runs the envs and learners make, "
                           "by name (gym-hopper-sac); empty: all of them")
    protocol: str = option("ctjax", "ctjax, or authors: the authors' code's protocol")
    time_limit: float | None = option(None, "seconds before every run checkpoints and stops",
                                      POSITIVE)
    gpus: int = option(0, "the first N GPUs; 0: all", NON_NEGATIVE)
    workers: int = option(0, "programs per GPU at once; 0: as many as its memory holds",
                          NON_NEGATIVE)


OWN_KEYS = tuple(leaf.key for leaf in leaves(StudyOptions))


def _split(argv: list[str]) -> tuple[StudyOptions, tuple[str, ...]]:
    own, extra = {}, []
    for arg in argv:
        key, sep, value = arg.partition("=")
        if not sep:
            raise ConfigError(f"{arg!r} is not key=value; e.g. out=runs/paper seeds=10")
        if key in OWN_KEYS:
            own[key] = value
        else:
            extra.append(arg)
    return parse_settings(StudyOptions, own, {"protocol": ("ctjax", "authors")}), tuple(extra)


def _names(key: str, text: str, allowed: tuple[str, ...]) -> tuple[str, ...]:
    names = tuple(n for n in text.split(",") if n)
    if not names or any(n not in allowed for n in names):
        raise ConfigError(f"{key}={text!r} is not allowed; allowed: a comma-separated "
                          f"subset of {','.join(allowed)}")
    return names


def planned_runs(argv: list[str]) -> tuple[StudyOptions, list[study.StudyRun]]:
    """The study command's options and the runs its ``argv`` asks for, in the study's order;
    bad input raises :class:`ConfigError`."""
    options, extra = _split(argv)
    if options.out is None:
        raise ConfigError("out= is required; e.g. out=runs/paper")
    envs = _names("envs", options.envs, study.ENVS + study.GYM_ENVS)
    learners = _names("learners", options.learners, study.LEARNERS)
    prefix = "authors-" if options.protocol == "authors" else ""
    planned = study.runs(envs, learners, options.seeds, extra, prefix)
    if options.runs:
        wanted = _names("runs", options.runs, tuple(run.name for run in planned))
        planned = [run for run in planned if run.name in wanted]
    return options, planned


def table1(argv: list[str]) -> int:
    options, planned = planned_runs(argv)
    out = Path(options.out)
    programs = [parse([*run.argv, "out=unused"]).program for run in planned]  # all checked
    try:
        study.write_manifest(out, "table1", planned)
    except ValueError as error:
        raise ConfigError(str(error)) from None
    gpus = runner.gpu_ids(options.gpus)
    per_card = (options.workers
                or runner.default_workers(programs, len(gpus), runner.card_bytes()))
    daemon = mps.Daemon(out / "mps") if gpus and per_card > 1 else None
    ordered = runner.longest_first(planned, programs, "gpu" if gpus else "cpu")
    return runner.run_study(out, ordered, runner.workers_for(gpus, per_card),
                            options.time_limit, daemon=daemon)


def build_report(directory: Path, to: Path | None = None, figures: bool = True) -> Path:
    """Writes ``table1.md`` and, with ``figures``, the figures into ``to``
    (``directory/report``). Raises ``ValueError``, writing nothing, when no run has finished."""
    from ctjax.study import report as tables

    runs = tables.load_study(directory)
    if not runs:
        raise ValueError(f"report: no finished run under {str(directory)!r}; a run is finished "
                         "once it has its evaluations of the final window")
    to = to or directory / "report"
    to.mkdir(parents=True, exist_ok=True)
    (to / "table1.md").write_text(tables.markdown(runs))
    if figures:
        from ctjax.study import figures as plots

        plots.draw_all(runs, to)
    return to


def report(argv: list[str]) -> int:
    directory = Path(argv[0])
    to = next((Path(a.partition("=")[2]) for a in argv[1:] if a.startswith("to=")), None)
    if not directory.is_dir():
        raise ConfigError(f"report: {str(directory)!r} is not a directory; allowed: a study's "
                          "out directory")
    try:
        written = build_report(directory, to)
    except ValueError as error:
        raise ConfigError(str(error)) from None
    print(f"ctjax: report written to {written.absolute()}")
    return 0


def compare(argv: list[str]) -> int:
    from ctjax.study import compare as comparison

    directories = [Path(a) for a in argv if not a.startswith("to=")]
    to = next((Path(a.partition("=")[2]) for a in argv if a.startswith("to=")), None)
    if len(directories) != 2:
        raise ConfigError("usage: python -m ctjax.reproduce compare FIRST SECOND [to=FILE]")
    for directory in directories:
        if not directory.is_dir():
            raise ConfigError(f"compare: {str(directory)!r} is not a directory; allowed: a "
                              "study's out directory")
    try:
        text = comparison.markdown(*directories)
    except ValueError as error:
        raise ConfigError(str(error)) from None
    if to is None:
        print(text, end="")
    else:
        to.write_text(text)
        print(f"ctjax: comparison written to {to.absolute()}")
    return 0


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    if any(arg in ("-h", "--help", "help") for arg in argv):
        print(__doc__.strip())
        return 0
    try:
        if argv[:1] == ["table1"]:
            return table1(argv[1:])
        if argv[:1] == ["report"] and len(argv) >= 2:
            return report(argv[1:])
        if argv[:1] == ["compare"]:
            return compare(argv[1:])
        raise ConfigError("usage: python -m ctjax.reproduce table1 out=DIR [key=value ...] | "
                          "report DIR | compare FIRST SECOND")
    except ConfigError as error:
        print(f"ctjax: error: {error}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    raise SystemExit(main())
