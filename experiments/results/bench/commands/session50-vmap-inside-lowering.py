"""Session 50, CPU machine: the learning program's lowering with the member vmap outside the
chunk's scan, as `programs.lowered_program` builds it (`jit(vmap(scan(learn_step)))`), against
inside it (`jit(scan(vmap(learn_step)))`, which spares the scan's batching rule a pass over its
body). Hopper SAC+c.t., 16 members, the 200k-run settings, 5000-step chunk (SAC's policy delay
is 1, so a chunk's length is its number of learn steps). The inside variant needs the
per-member step, which `make_trainer` keeps to itself: make a patched copy first,
  mkdir -p probe/inside && git archive 8d8156e ctjax | tar -x -C probe/inside
  patch -d probe/inside -p1 < experiments/results/bench/commands/session50-vmap-inside.patch
then, from the repository root, one fresh process per row: `PYTHONPATH=probe/inside python
experiments/results/bench/commands/session50-vmap-inside-lowering.py outside|inside`.
`check` runs both for 2 members and an 8-step chunk and asserts the same state and metrics.
Results: NOTES, the session 21 bullet under change 10."""
import sys
import time

import jax
import numpy as np

sys.path.insert(0, "experiments")
import bench  # noqa: E402
from ctjax import programs  # noqa: E402


class Args:
    steps, warmup, devices = 200_000, 5000, 0


def inside_program(trainer, length):
    def learn(states, params):
        def body(states, _):
            return jax.vmap(trainer.learn_step, in_axes=(0, 0, None))(params, states, None)
        states, metrics = jax.lax.scan(body, states, length=length)
        states = jax.vmap(trainer.split_eval)(states)
        return states, jax.vmap(trainer.summarise, in_axes=(1, 0))(metrics, states)
    return learn


def lowered(variant, members, length):
    cfg = bench._cfg(Args, "hopper", "sac_ct", members)
    trainer, sharding, params, like, _ = bench._built(cfg)
    started = time.perf_counter()
    if variant == "outside":
        program = programs.lowered_program(trainer, ("learn", length), like, params, sharding)
    else:
        program = jax.jit(inside_program(trainer, length), donate_argnums=0,
                          in_shardings=(sharding, sharding),
                          out_shardings=sharding).lower(like, params)
    return program, time.perf_counter() - started, trainer, params


def check():
    results = []
    for variant in ("outside", "inside"):
        program, _, trainer, params = lowered(variant, 2, 8)
        state = jax.jit(jax.vmap(trainer.init))(params)
        results.append(program.compile()(state, params))
    jax.tree.map(lambda a, b: np.testing.assert_allclose(a, b, rtol=1e-5, atol=1e-6), *results)
    print("check: the two programs give the same state and metrics")


if __name__ == "__main__":
    if sys.argv[1] == "check":
        check()
    else:
        print(sys.argv[1], "lowered in", round(lowered(sys.argv[1], 16, 5000)[1], 2), "s")
