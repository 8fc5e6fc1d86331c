"""The wheel holds every module of the source tree (``pip install -e`` would hide a
sub-package that the wheel leaves out), and the locks in ``requirements/`` agree with
``pyproject.toml``."""

import shutil
import subprocess
import sys
import tomllib
import zipfile
from pathlib import Path

import pytest
from packaging.requirements import Requirement
from packaging.utils import canonicalize_name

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


# Each lock, and the extras of pyproject.toml it resolves beside the core dependencies.
LOCKS = {"cpu.txt": ("test", "report", "gym", "plot"), "gpu.txt": ("cuda13", "gym", "report"),
         "gpu-mjx42.txt": ("cuda13", "gym", "report")}


def _pins(lock: Path) -> dict[str, str]:
    pins = {}
    for line in lock.read_text().splitlines():
        if line.strip() and not line.startswith("#"):
            name, _, version = line.partition("==")
            pins[canonicalize_name(name)] = version.strip()
    return pins


@pytest.mark.parametrize("lock", sorted(LOCKS))
def test_each_lock_pins_a_version_of_every_requirement_that_pyproject_allows(lock):
    project = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]
    required = [*project["dependencies"],
                *(r for extra in LOCKS[lock] for r in project["optional-dependencies"][extra])]
    pins = _pins(ROOT / "requirements" / lock)
    for text in required:
        requirement = Requirement(text)
        name = canonicalize_name(requirement.name)
        assert name in pins, f"{lock} has no {name}"
        assert requirement.specifier.contains(pins[name], prereleases=True), (
            f"{lock} pins {name}=={pins[name]}, which pyproject.toml's {text!r} refuses")
        for extra in requirement.extras:  # jax[cuda13]: its plugin at jax's own version
            if extra.startswith("cuda"):
                assert pins.get(f"jax-{extra}-plugin") == pins["jax"], (lock, extra)
