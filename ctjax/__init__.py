"""ctjax: SAC and TD3, with and without Continuous Transition (Lin et al., ICRA 2021), on MJX
tasks, many seeds and variants in one compiled JAX program.

    import ctjax

    cfg = ctjax.Config.parse(["env=hopper", "algo=sac_ct", "seeds=2", "steps=20000"])
    run_dir = ctjax.run(cfg)                # trains; returns the run directory
    logs = ctjax.load_run(run_dir)          # eval.csv and train.csv as arrays
    print(logs.scores("sac_ct"))            # each seed's return at the end of the run

``ctjax.run(cfg)`` prints its progress as the command line does (:mod:`ctjax.console`);
``ctjax.run(cfg, progress)`` reports it through ``progress(step, info)`` instead (see
:mod:`ctjax.runner`). The command line, ``python -m ctjax.train``, is a thin shell around it.
"""

from ctjax.config import Config
from ctjax.errors import ConfigError

__all__ = ["Config", "ConfigError", "RunLogs", "load_run", "run"]
__version__ = "0.1.0"


def __getattr__(name: str):
    """``run``, ``load_run`` and ``RunLogs`` import JAX and numpy on first use, so that a
    command's ``--help`` and its one-line errors come before that cost."""
    if name == "run":
        from ctjax.console import run

        return run
    if name in ("load_run", "RunLogs"):
        from ctjax import logs

        return getattr(logs, name)
    raise AttributeError(f"module 'ctjax' has no attribute {name!r}")
