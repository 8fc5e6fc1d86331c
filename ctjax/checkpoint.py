"""Checkpoints of the whole training state with orbax, and their compatibility checks.

A checkpoint holds, for every member, the agent (params, optimiser states, targets, alpha),
the c.t. state (discriminator, beta and their optimisers), the replay buffer, the env state,
the PRNG key and the step; beside it, as JSON, what identifies the run (env, members, shapes)
and how many log rows had been written. orbax writes each step into a temporary directory and
renames it when complete, so a crash mid-write leaves the previous checkpoint usable. Arrays
are stored with tensorstore and metadata as JSON: nothing is pickled.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import jax
import jax.numpy as jnp
import orbax.checkpoint as ocp

from ctjax.errors import CheckpointError



def _pack(state: Any) -> dict[str, Any]:
    """The state's non-empty leaves by position; orbax refuses zero-size arrays, and MJX's
    data has several (e.g. actuator activations of a model without any)."""
    return {str(i): leaf for i, leaf in enumerate(jax.tree.leaves(state)) if leaf.size}


def _unpack(packed: dict[str, Any], like: Any) -> Any:
    """Inverse of :func:`_pack`; ``like``'s leaves give the shapes and the sharding."""
    leaves, treedef = jax.tree.flatten(like)
    empty = lambda leaf: jax.device_put(jnp.zeros(leaf.shape, leaf.dtype), leaf.sharding)
    return treedef.unflatten([packed[str(i)] if leaf.size else empty(leaf)
                              for i, leaf in enumerate(leaves)])


def _manager(run_dir: Path, keep: int = 2) -> ocp.CheckpointManager:
    options = ocp.CheckpointManagerOptions(max_to_keep=keep, create=True)
    return ocp.CheckpointManager((run_dir / "checkpoints").absolute(), options=options)


def identity(cfg, members: int, state: Any) -> dict:
    """What a checkpoint must match to be resumed by this run. ``state_arrays`` (the number of
    arrays in the state) names a checkpoint of another state layout, e.g. one written before
    the env state held ``envs.Physics`` only, where reading it would fail without a reason."""
    shapes = {"obs": list(state.env.obs.shape), "buffer": list(state.buffer.ended.shape)}
    return {"env": cfg.env, "learner": cfg.learner, "members": members, "shapes": shapes,
            "state_arrays": len(jax.tree.leaves(state))}


def save(run_dir: Path, step: int, state: Any, meta: dict, keep: int) -> None:
    """Writes ``state`` and ``meta`` as checkpoint ``step`` and waits until it is complete."""
    with _manager(run_dir, keep) as manager:
        manager.save(step, args=ocp.args.Composite(state=ocp.args.StandardSave(_pack(state)),
                                                   meta=ocp.args.JsonSave(meta)))
        manager.wait_until_finished()


def latest(run_dir: Path) -> int | None:
    directory = run_dir / "checkpoints"
    if not directory.is_dir():
        return None
    with _manager(run_dir) as manager:
        return manager.latest_step()


def restore(run_dir: Path, like: Any, expected: dict) -> tuple[Any, dict]:
    """Restores the newest complete checkpoint shaped and sharded like ``like`` (leaves of
    ``jax.ShapeDtypeStruct`` with a sharding); orbax reshards, so the device count may differ
    from the saving run's. One-line errors otherwise."""
    step = latest(run_dir)
    if step is None:
        raise CheckpointError(f"resume={str(run_dir)!r} has no complete checkpoint under "
                              "checkpoints/ (it stopped before its first); allowed: delete it "
                              f"(rm -r {run_dir}) and start the run again")
    with _manager(run_dir) as manager:
        try:
            meta = manager.restore(step, args=ocp.args.Composite(
                meta=ocp.args.JsonRestore()))["meta"]
        except Exception as error:  # orbax raises many types for unreadable files
            raise CheckpointError(f"checkpoint {step} in {run_dir} is unreadable: "
                              f"{type(error).__name__}") from None
        for key, value in expected.items():
            if meta.get("identity", {}).get(key) != value:
                raise CheckpointError(f"checkpoint {step} in {run_dir} does not match this run: "
                                  f"{key}={meta.get('identity', {}).get(key)!r}, run has "
                                  f"{value!r}")
        try:
            packed = manager.restore(step, args=ocp.args.Composite(
                state=ocp.args.StandardRestore(_pack(like))))["state"]
        except Exception as error:
            raise CheckpointError(f"checkpoint {step} in {run_dir} is unreadable: "
                              f"{type(error).__name__}") from None
    return _unpack(packed, like), meta
