"""ctjax: SAC and TD3, with and without Continuous Transition (Lin et al., ICRA 2021), on MJX
tasks, many seeds and variants in one compiled JAX program.

    import ctjax
    cfg = ctjax.Config.parse(["env=hopper", "algo=sac_ct", "seeds=4", "steps=20000"])
    run_dir = ctjax.run(cfg)                # writes the run directory, returns its path
    logs = ctjax.load_run(run_dir)          # evaluations and training rows as arrays
    logs.evals["sac_ct"][20000]             # each seed's return at step 20000
"""

from ctjax.config import Config, ConfigError
from ctjax.logs import RunLogs, load_run
from ctjax.runner import run

__all__ = ["Config", "ConfigError", "RunLogs", "load_run", "run"]
__version__ = "0.1.0"
