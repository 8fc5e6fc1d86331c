"""The Python API as the README shows it: its example runs as written, on tiny settings."""

import ast
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import ctjax
from tests.conftest import TINY, override

README = Path(__file__).parents[1] / "README.md"


def readme_example(*changes: str) -> str:
    """The README's Python example, with ``changes`` set in the settings it parses."""
    section = README.read_text().split("## Python API", 1)[1]
    code = re.search(r"```python\n(.*?)```", section, re.DOTALL).group(1)
    settings = re.search(r"Config\.parse\((\[.*?\])\)", code)
    argv = override(ast.literal_eval(settings.group(1)), *changes)
    return code[:settings.start(1)] + repr(argv) + code[settings.end(1):]


@pytest.mark.xdist_group("hopper_run")  # the same program as conftest.hopper_run's
def test_the_readme_example_trains_and_loads_each_seeds_score(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    namespace = {}
    exec(readme_example(*TINY), namespace)
    run_dir, logs = namespace["run_dir"], namespace["logs"]
    assert run_dir.is_dir() and (run_dir / "summary.json").is_file()
    scores = logs.scores("sac_ct")
    assert scores.shape == (2,) and np.all(np.isfinite(scores))
    assert str(scores) in capsys.readouterr().out


def test_importing_the_package_loads_no_jax_until_a_run_needs_it():
    """A notebook or a report reads logs and parses configs without JAX starting up."""
    code = ("import sys, ctjax; ctjax.Config.parse(['env=ant', 'out=x']); ctjax.load_run; "
            "assert callable(ctjax.run); assert not any(m == 'jax' or m.startswith('jax.') "
            "for m in sys.modules), sorted(m for m in sys.modules if m.startswith('jax'))[:5]")
    subprocess.run([sys.executable, "-c", code], check=True, capture_output=True, text=True)
    with pytest.raises(ctjax.ConfigError, match="unknown key"):
        ctjax.Config.parse(["envv=hopper"])
