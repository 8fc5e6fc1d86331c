"""The Python API as the README shows it: its example runs as written, on tiny settings."""

import re
from pathlib import Path

import numpy as np
import pytest

import ctjax
from ctjax import config
from tests.conftest import TINY, override

README = Path(__file__).parents[1] / "README.md"


def readme_example() -> str:
    section = README.read_text().split("## Python API", 1)[1]
    return re.search(r"```python\n(.*?)```", section, re.DOTALL).group(1)


@pytest.mark.xdist_group("hopper_run")  # the same program as conftest.hopper_run's
def test_the_readme_example_trains_and_loads_each_seeds_score(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    monkeypatch.setattr(ctjax.Config, "parse",
                        classmethod(lambda cls, argv: config.parse(override(argv, *TINY))))
    example = readme_example()
    assert len(example.strip().splitlines()) <= 6
    namespace = {}
    exec(example, namespace)
    run_dir, logs = namespace["run_dir"], namespace["logs"]
    assert run_dir.is_dir() and (run_dir / "summary.json").is_file()
    scores = logs.scores("sac_ct")
    assert scores.shape == (2,) and np.all(np.isfinite(scores))
    assert str(scores) in capsys.readouterr().out


def test_the_package_exposes_what_a_notebook_needs():
    assert set(ctjax.__all__) == {"Config", "ConfigError", "RunLogs", "load_run", "run"}
    with pytest.raises(ctjax.ConfigError, match="unknown key"):
        ctjax.Config.parse(["envv=hopper"])
