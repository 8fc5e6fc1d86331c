"""Runs, resumes and reports the paper's study.

    python -m ctjax.reproduce table1 out=runs/paper seeds=10          # every run, or the rest
    python -m ctjax.reproduce table1 out=runs/paper envs=hopper,ant learners=sac time_limit=540
    python -m ctjax.reproduce table1 out=runs/gym envs=gym/hopper,gym/ant learners=sac
    python -m ctjax.reproduce table1 out=runs/paper workers=8          # 8 programs per GPU
    python -m ctjax.reproduce table1 out=runs/paper envs=hopper,ant learners=sac protocol=authors
    python -m ctjax.reproduce report runs/paper                        # no GPU needed

``table1`` writes ``manifest.json`` in ``out`` and runs the study's runs
(:mod:`ctjax.study.runner`), ``workers`` per GPU at once under CUDA MPS (default: as many as
the card's memory holds, up to 8; ``workers=1``: one at a time). ``gpus=N`` uses the first N
GPUs. Other ``key=value`` arguments are passed to every run (e.g. ``steps=2000`` for a smoke
test). ``protocol=authors`` runs SAC and SAC+c.t. (TD3 and TD3+c.t.) under the authors' code's
protocol (no random warm-up, updates in bursts at episode ends, 3 hidden layers), as runs named
``authors-<env>-<learner>`` that the report compares with ctjax's. ``time_limit=S`` checkpoints every run still going after S seconds and starts no new
one, so that a lease of a few minutes can carry the study forward; call again to continue.

``report DIR [to=DIR]`` writes the tables of :mod:`ctjax.study.report` and the figures of
:mod:`ctjax.study.figures`, from the runs' logs alone, into ``DIR/report``.
"""

from __future__ import annotations

import sys
from pathlib import Path

from ctjax.config import ConfigError, parse
from ctjax.study import plan as study
from ctjax.study import mps, runner

OWN_KEYS = ("out", "seeds", "envs", "learners", "time_limit", "gpus", "workers", "protocol")


def _split(argv: list[str]) -> tuple[dict, tuple[str, ...]]:
    own, extra = {}, []
    for arg in argv:
        key, sep, value = arg.partition("=")
        if not sep:
            raise ConfigError(f"{arg!r} is not key=value; e.g. out=runs/paper seeds=10")
        if key in OWN_KEYS:
            own[key] = value
        else:
            extra.append(arg)
    return own, tuple(extra)


def _names(own: dict, key: str, default: tuple[str, ...],
           allowed: tuple[str, ...] | None = None) -> tuple[str, ...]:
    allowed = allowed or default
    names = tuple(n for n in own.get(key, ",".join(default)).split(",") if n)
    unknown = [n for n in names if n not in allowed]
    if unknown or not names:
        raise ConfigError(f"{key}={own.get(key)!r} is not allowed; allowed: a comma-separated "
                          f"subset of {','.join(allowed)}")
    return names


def _number(own: dict, key: str, kind: type, default):
    if key not in own:
        return default
    try:
        value = kind(own[key])
    except ValueError:
        value = -1
    if value < 0 or (kind is int and key == "seeds" and value == 0):
        raise ConfigError(f"{key}={own[key]!r} is not allowed; allowed: a positive "
                          f"{'integer' if kind is int else 'number'}")
    return value


def table1(argv: list[str]) -> int:
    own, extra = _split(argv)
    if "out" not in own:
        raise ConfigError("out= is required; e.g. out=runs/paper")
    out = Path(own["out"])
    envs = _names(own, "envs", study.ENVS, study.ENVS + study.GYM_ENVS)
    learners = _names(own, "learners", study.LEARNERS)
    seeds = _number(own, "seeds", int, 10)
    time_limit = _number(own, "time_limit", float, None)
    protocol = _names(own, "protocol", ("ctjax",), ("ctjax", "authors"))
    if len(protocol) > 1:
        raise ConfigError(f"protocol={own['protocol']!r} is not allowed; allowed: ctjax, authors")
    prefix = "authors-" if protocol == ("authors",) else ""
    planned = study.runs(envs, learners, seeds, extra, prefix)
    programs = [parse([*run.argv, "out=unused"]).program for run in planned]  # all checked
    try:
        study.write_manifest(out, "table1", planned)
    except ValueError as error:
        raise ConfigError(str(error)) from None
    gpus = runner.gpu_ids(_number(own, "gpus", int, 0))
    per_card = (_number(own, "workers", int, 0)
                or runner.default_workers(programs, len(gpus), runner.card_bytes()))
    daemon = mps.Daemon(out / "mps") if gpus and per_card > 1 else None
    ordered = runner.longest_first(planned, programs, "gpu" if gpus else "cpu")
    return runner.run_study(out, ordered, runner.workers_for(gpus, per_card), time_limit,
                            daemon=daemon)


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
        raise ConfigError("usage: python -m ctjax.reproduce table1 out=DIR [key=value ...] | "
                          "report DIR")
    except ConfigError as error:
        print(f"ctjax: error: {error}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    raise SystemExit(main())
