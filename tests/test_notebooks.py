"""The notebooks run top to bottom: on the committed logs (``load``) and on a tiny study run
here (``smoke``), through nbclient."""

import json
from pathlib import Path

import nbformat
import pytest
from nbclient import NotebookClient

from ctjax.study.plan import STEPS

NOTEBOOKS = Path(__file__).resolve().parents[1] / "notebooks"
PAPER = NOTEBOOKS.parent / "experiments" / "results" / "paper"


# The ablations notebook's smoke run is the table1 notebook's, the same command on the same
# tiny study: one smoke run covers both, and each notebook's analysis runs on the committed logs.
CASES = [("table1.ipynb", "load"), ("table1.ipynb", "smoke"), ("ablations.ipynb", "load")]


@pytest.mark.parametrize(("name", "mode"), CASES)
def test_notebook_runs_and_shows_the_table_and_figures(name, mode, monkeypatch):
    monkeypatch.setenv("CTJAX_NOTEBOOK_MODE", mode)
    notebook = nbformat.read(NOTEBOOKS / name, as_version=4)
    NotebookClient(notebook, timeout=600, kernel_name="python3",
                   resources={"metadata": {"path": str(NOTEBOOKS)}}).execute()
    outputs = [o for cell in notebook.cells if cell.cell_type == "code" for o in cell.outputs]
    assert not [o for o in outputs if o.output_type == "error"]
    shown = [o for o in outputs if o.output_type == "display_data"]
    assert any("image/png" in o.data for o in shown)
    tables = [o.data["text/markdown"] for o in shown if "text/markdown" in o.data]
    assert tables and any("| hopper |" in table for table in tables)
    if mode == "load":  # the committed study has runs of both task families
        assert any("### Gymnasium's v4 tasks on MJX" in table for table in tables)
    if (name, mode) == ("table1.ipynb", "load"):  # runs shorter than the protocol's are kept apart
        steps = {run.name: json.loads((run / "summary.json").read_text())["steps"]
                 for run in PAPER.glob("gym-*") if (run / "summary.json").exists()}
        shorter = "".join(table for table in tables if "## Runs shorter than" in table)
        for run, n in steps.items():
            assert (f"| {run} | {n} |" in shorter) == (n < STEPS)
        (gym,) = [table for table in tables if "### Gymnasium's v4 tasks on MJX" in table]
        header = next(line for line in gym.splitlines() if line.startswith("| method |"))
        sac = next(line for line in gym.splitlines() if line.startswith("| SAC |"))
        envs, cells = (line.strip("| ").split(" | ")[1:] for line in (header, sac))
        for env, cell in zip(envs, cells, strict=True):
            assert cell.startswith("not run") == (steps.get(f"gym-{env}-sac") != STEPS)
    if mode == "smoke":
        assert any("hopper-" in o.get("data", {}).get("text/plain", "") for o in outputs)


def test_the_run_reading_notebook_plots_a_committed_run_and_its_scores():
    notebook = nbformat.read(NOTEBOOKS / "read_a_run.ipynb", as_version=4)
    NotebookClient(notebook, timeout=300, kernel_name="python3",
                   resources={"metadata": {"path": str(NOTEBOOKS)}}).execute()
    outputs = [o for cell in notebook.cells if cell.cell_type == "code" for o in cell.outputs]
    assert not [o for o in outputs if o.output_type == "error"]
    assert any("image/png" in o.get("data", {}) for o in outputs)
    assert "sac_ct" in outputs[-1]["data"]["text/plain"]
