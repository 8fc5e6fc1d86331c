"""Size and write time of one checkpoint of a full-length run, and what its parts weigh.

Builds the train state of ``env`` x ``members`` with a buffer of ``steps`` transitions (filled
with random numbers, as a full buffer would be: zeros would compress unrealistically), writes
it with ctjax.checkpoint.save, and prints a JSON line with the sizes and the time.

    python experiments/checkpoint_cost.py [env=hopper members=16 steps=200000 out=DIR]
"""

from __future__ import annotations

import json
import shutil
import sys
import tempfile
import time
from pathlib import Path

import jax
import numpy as np

from ctjax import checkpoint, config
from ctjax.members import expand, member_params
from ctjax.trainer import make_trainer


def _bytes(tree) -> int:
    return sum(x.size * x.dtype.itemsize for x in jax.tree.leaves(tree))


def main(argv: list[str]) -> None:
    args = dict(a.split("=", 1) for a in argv)
    members, steps = int(args.get("members", 16)), int(args.get("steps", 200_000))
    cfg = config.parse([f"env={args.get('env', 'hopper')}", "algo=sac_ct", f"seeds={members}",
                        f"steps={steps}", "out=unused"]).program
    trainer = make_trainer(cfg)
    state = jax.jit(jax.vmap(trainer.init))(member_params(expand(cfg)))
    rng = np.random.default_rng(0)
    data = jax.tree.map(lambda x: rng.standard_normal(x.shape, np.float32), state.buffer.data)
    state = state.replace(buffer=state.buffer.replace(data=data))
    out = Path(args.get("out") or tempfile.mkdtemp())
    started = time.perf_counter()
    checkpoint.save(out, steps, state, {"step": steps}, keep=1)
    seconds = time.perf_counter() - started
    on_disk = sum(p.stat().st_size for p in (out / "checkpoints").rglob("*") if p.is_file())
    print(json.dumps({
        "env": cfg.env, "members": members, "buffer_steps": steps,
        "state_bytes": _bytes(state), "buffer_bytes": _bytes(state.buffer),
        "agent_bytes": _bytes(state.agent), "mixing_bytes": _bytes(state.mixing),
        "env_bytes": _bytes(state.env), "on_disk_bytes": on_disk,
        "write_seconds": round(seconds, 2), "device": jax.devices()[0].device_kind,
        "jax": jax.__version__}))
    if "out" not in args:
        shutil.rmtree(out)


if __name__ == "__main__":
    main(sys.argv[1:])
