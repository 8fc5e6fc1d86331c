"""Where members live: the member axis sharded over devices with JAX's own SPMD machinery.

Every leaf of the train state, the member params and the chunk metrics has a leading
[members] axis; one :class:`jax.sharding.NamedSharding` on a 1-D mesh (axis ``members``) splits
that axis evenly over the devices, and XLA runs each device's members where they live. Members
never talk to each other, so the compiled program has no cross-device communication inside a
chunk; only the host's log fetch gathers.

Several hosts join through :func:`join_hosts` (``jax.distributed.initialize()``), after which
``jax.devices()`` lists every host's devices and the same mesh spans them.
"""

from __future__ import annotations

import os
from collections.abc import Mapping
from typing import Any

import jax
import numpy as np
from jax.experimental import multihost_utils
from jax.sharding import Mesh, NamedSharding, PartitionSpec

from ctjax.errors import DeviceError


AXIS = "members"




def host_arguments(environ: Mapping[str, str]) -> dict[str, int] | None:
    """The arguments of ``jax.distributed.initialize()`` when the environment describes several
    processes: ``JAX_COORDINATOR_ADDRESS`` (with ``JAX_NUM_PROCESSES`` and ``JAX_PROCESS_ID``),
    or a Slurm or Open MPI launch of more than one task; ``None`` for a single process."""
    counts = [environ.get("SLURM_NTASKS", "1"), environ.get("OMPI_COMM_WORLD_SIZE", "1")]
    if "JAX_COORDINATOR_ADDRESS" not in environ and all(int(c) <= 1 for c in counts):
        return None
    return {name: int(environ[variable]) for name, variable in
            (("num_processes", "JAX_NUM_PROCESSES"), ("process_id", "JAX_PROCESS_ID"))
            if variable in environ}


def join_hosts(environ: Mapping[str, str] = os.environ) -> bool:
    """Joins the other processes (:func:`host_arguments`) unless this is the only one or it has
    joined already. Returns whether it did."""
    arguments = host_arguments(environ)
    if arguments is None or jax.distributed.is_initialized():
        return False
    jax.distributed.initialize(**arguments)
    return True


def is_first_process() -> bool:
    """Whether this process writes the logs (the only one, or host 0 of several)."""
    return jax.process_index() == 0


def member_sharding(members: int, devices: int = 0) -> NamedSharding:
    """The sharding of the member axis over the first ``devices`` devices (0: all of them).

    Raises DeviceError when the members do not split evenly: padding would train members that
    nobody asked for, so the user picks the count.
    """
    available = jax.devices()
    count = devices or len(available)
    if count > len(available):
        raise DeviceError(f"devices={devices} is more than the {len(available)} "
                          f"{available[0].platform} devices here; allowed: 0 (all) to "
                          f"{len(available)}")
    if jax.process_count() > 1 and count != len(available):
        raise DeviceError(f"devices={devices} leaves out other hosts' devices; allowed with "
                          f"{jax.process_count()} processes: 0 (all {len(available)})")
    if members % count:
        divisors = [d for d in range(1, len(available) + 1) if members % d == 0]
        raise DeviceError(f"{members} members do not split evenly over {count} devices; "
                          f"allowed: a member count (seeds x variants) that is a multiple of "
                          f"{count}, or devices= one of {divisors}")
    mesh = Mesh(np.asarray(available[:count]), (AXIS,))
    return NamedSharding(mesh, PartitionSpec(AXIS))


def place(tree: Any, sharding: NamedSharding) -> Any:
    """Host (numpy) arrays with a leading member axis -> global arrays sharded by ``sharding``;
    every process passes the same values and keeps the rows of its own devices."""
    return jax.tree.map(lambda x: jax.make_array_from_callback(
        np.shape(x), sharding, lambda index: np.asarray(x)[index]), tree)


def abstract(tree: Any, sharding: NamedSharding) -> Any:
    """Shapes and dtypes of ``tree`` with ``sharding``: the target a checkpoint restores into."""
    return jax.tree.map(lambda x: jax.ShapeDtypeStruct(x.shape, x.dtype, sharding=sharding),
                        tree)


def fetch(tree: Any) -> Any:
    """Device arrays -> numpy on this host, gathered from every process when there are several."""
    if jax.process_count() > 1:
        return multihost_utils.process_allgather(tree, tiled=True)
    return jax.device_get(tree)
