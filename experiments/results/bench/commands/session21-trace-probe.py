"""Session 21 (CPU machine): the learning program traced with and without the member vmap,
twice each in one process. Run from the repository root. Result: NOTES, "Change 10"."""
import sys
import time
from functools import partial

import jax

sys.path.insert(0, "experiments")
import bench  # noqa: E402
from ctjax import config  # noqa: E402

cfg = config.parse(["env=hopper", "algo=sac_ct", "seeds=2", "steps=200000",
                    "train.warmup=5000", "out=unused"])
trainer, _, params, like, _ = bench._built(cfg)


def one_member(tree):
    return jax.tree.map(lambda x: jax.ShapeDtypeStruct(x.shape[1:], x.dtype), tree)


def trace_s(fn, *args) -> float:
    started = time.perf_counter()
    jax.make_jaxpr(fn)(*args)  # a new make_jaxpr of a new partial: the top level is not cached
    return time.perf_counter() - started


for _ in range(2):
    learn = partial(trainer.learn, length=cfg.eval.every)
    vmapped = trace_s(jax.vmap(learn), like, params)
    alone = trace_s(learn, one_member(like), one_member(params))
    print(f"vmapped trace {vmapped:.2f} s, one member trace {alone:.2f} s")
