"""Session 21 (CPU machine): the learning program traced with and without the member vmap,
twice each in one process; run from the repository root. Result: NOTES, "Change 10"."""
import time, sys
from functools import partial
sys.path.insert(0, "experiments")
import jax
from ctjax import config, programs
import bench
cfg = config.parse(["env=hopper", "algo=sac_ct", "seeds=2", "steps=200000", "train.warmup=5000", "out=unused"])
trainer, sharding, params, like, build_s = bench._built(cfg)
L = cfg.eval.every
one = lambda t: jax.tree.map(lambda x: jax.ShapeDtypeStruct(x.shape[1:], x.dtype), t)
s1, p1 = one(like), one(params)
for rep in range(2):
    t = time.perf_counter(); jax.make_jaxpr(jax.vmap(partial(trainer.learn, length=L)))(like, params); a = time.perf_counter() - t
    t = time.perf_counter(); jax.make_jaxpr(partial(trainer.learn, length=L))(s1, p1); b = time.perf_counter() - t
    print(f"vmapped trace {a:.2f} s, one member trace {b:.2f} s")
t = time.perf_counter(); programs.lowered_program(trainer, ("learn", L), like, params, sharding); print("lowered", time.perf_counter() - t)
