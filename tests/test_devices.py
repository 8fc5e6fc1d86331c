"""Members sharded over devices: 4 forced CPU devices against 1, resume on another count, and
the multi-host start."""

import csv
import json
import os
import subprocess
import sys

import numpy as np
import pytest

from ctjax import devices
from ctjax.devices import DeviceError

pytestmark = pytest.mark.xdist_group("multidevice")  # one worker runs the 4-device process once


def _rows(path):
    with open(path, newline="") as file:
        return list(csv.DictReader(file))


def _numbers(rows, columns):
    return np.array([[float(r[c]) for c in columns] for r in rows])


@pytest.fixture(scope="module")
def sharded_runs(tmp_path_factory):
    out = tmp_path_factory.mktemp("multidevice")
    flags = f"{os.environ.get('XLA_FLAGS', '')} --xla_force_host_platform_device_count=4"
    env = {**os.environ, "XLA_FLAGS": flags.strip(), "JAX_PLATFORMS": "cpu"}
    subprocess.run([sys.executable, "-m", "tests.multidevice", str(out)], env=env, check=True,
                   cwd=os.path.dirname(os.path.dirname(__file__)), timeout=600)
    return out, json.loads((out / "report.json").read_text())


def test_four_devices_match_one_device_member_for_member(sharded_runs):
    out, report = sharded_runs
    assert report["devices"] == 4 and report["initial_identical"]
    one, four = _rows(out / "one" / "eval.csv"), _rows(out / "four" / "eval.csv")
    assert [r["seed"] for r in one] == [r["seed"] for r in four] and len(one) == 8
    columns = ["return_mean", "return_std"]
    assert one[:4] == four[:4]  # the first evaluation, every member
    np.testing.assert_allclose(_numbers(four, columns), _numbers(one, columns), rtol=1e-4,
                               atol=1e-6)
    losses = ["critic_loss", "actor_loss", "q_mean", "alpha", "beta", "distance"]
    learned = lambda name: [r for r in _rows(out / name / "train.csv") if r["phase"] == "learn"]
    np.testing.assert_allclose(_numbers(learned("four"), losses), _numbers(learned("one"), losses),
                               rtol=1e-3, atol=1e-6)
    summary = json.loads((out / "four" / "summary.json").read_text())
    assert summary["timing"]["devices"] == 4


def test_a_run_checkpointed_on_four_devices_resumes_on_two(sharded_runs):
    out, _ = sharded_runs
    moved, straight = _rows(out / "moved" / "eval.csv"), _rows(out / "four" / "eval.csv")
    assert [r["step"] for r in moved] == [r["step"] for r in straight]
    assert moved[:4] == straight[:4]  # written before the move
    np.testing.assert_allclose(_numbers(moved, ["return_mean"]),
                               _numbers(straight, ["return_mean"]), rtol=1e-4, atol=1e-6)
    assert json.loads((out / "moved" / "summary.json").read_text())["timing"]["devices"] == 2


def test_members_that_do_not_split_over_the_devices_fail_in_one_line(sharded_runs):
    _, report = sharded_runs
    assert report["uneven_exit"] == 2 and not report["uneven_wrote"]
    message = report["uneven_error"].strip()
    assert "\n" not in message and "3 members" in message and "devices= one of [1, 3]" in message


def test_more_devices_than_exist_is_a_config_error():
    with pytest.raises(DeviceError, match="devices=64 is more than"):
        devices.member_sharding(64, 64)


def test_hosts_join_only_when_a_launcher_describes_several_processes():
    assert devices.host_arguments({}) is None
    assert devices.host_arguments({"SLURM_NTASKS": "1", "OMPI_COMM_WORLD_SIZE": "1"}) is None
    assert devices.host_arguments({"SLURM_NTASKS": "4"}) == {}
    assert devices.host_arguments({"OMPI_COMM_WORLD_SIZE": "2"}) == {}
    assert devices.host_arguments({"JAX_COORDINATOR_ADDRESS": "10.0.0.1:1234",
                                   "JAX_NUM_PROCESSES": "2", "JAX_PROCESS_ID": "1"}) == {
        "num_processes": 2, "process_id": 1}
    assert not devices.join_hosts({})  # a single process joins nobody
