"""The wheel holds every module of the source tree: ``pip install -e`` would hide a
sub-package that the wheel leaves out."""

import shutil
import subprocess
import sys
import zipfile
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


@pytest.mark.xdist_group("packaging")
def test_the_wheel_holds_every_module(tmp_path):
    source = tmp_path / "source"  # a copy: a build/ left in the checkout could add old files
    shutil.copytree(ROOT / "ctjax", source / "ctjax",
                    ignore=shutil.ignore_patterns("__pycache__"))
    for name in ("pyproject.toml", "README.md"):
        shutil.copy(ROOT / name, source / name)
    subprocess.run([sys.executable, "-m", "pip", "wheel", "--no-deps", "--no-build-isolation",
                    "-q", "-w", str(tmp_path), str(source)], check=True, capture_output=True)
    wheel, = tmp_path.glob("ctjax-*.whl")
    packed = {name for name in zipfile.ZipFile(wheel).namelist() if name.endswith(".py")}
    modules = {path.relative_to(ROOT).as_posix() for path in (ROOT / "ctjax").rglob("*.py")}
    assert "ctjax/tasks/physics.py" in modules and modules == packed
