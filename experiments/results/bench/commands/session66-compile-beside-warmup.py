"""Probe (session 66): why does the learning program compile 9-12 s longer beside the running
warm-up than alone? Either the card is shared (XLA's GEMM autotuner times candidate kernels on
the GPU that the warm-up's loop holds), or the host is (the calling thread drives the loop).

Every mode, in a fresh process: the init and warm-up programs lowered and compiled, the init
run, the warm-up run once (timed: the warm-up alone); then the learning program lowered and
compiled in a thread while the main thread
  idle   waits;
  busy   runs the warm-up program again and again, as a run does, until the compile is done;
  spin   spins in Python (holding the GIL between switches);
  busyN  runs the warm-up N times (N from 1 to 9), then waits (`warmups_ended_at_s`: when each
         ended, in seconds from the compile's start; added after the first call's `busy` rows
         did not end);
and `idle0`, `busy0` the same with the learning program at `xla_gpu_autotune_level` 0 (no
kernel is timed on the GPU). One JSON line per process:

    for mode in busy idle busy0 idle0 idle busy spin; do
      python3 experiments/results/bench/commands/session66-compile-beside-warmup.py $mode
    done

from the repository root, with PYTHONPATH naming the wheels' site and the checkout. Optional
arguments after the mode, `MEMBERS WARMUP` (16 5000 by default), make a small smoke test.
"""
import json
import sys
import time
from concurrent.futures import ThreadPoolExecutor

import jax

sys.path.insert(0, "experiments")
import bench  # noqa: E402
from ctjax import programs  # noqa: E402

mode, members, warmup = (sys.argv[1:] + ["16", "5000"])[:3]
level0 = mode.endswith("0")


class Args:
    steps, warmup, devices = 200_000, int(warmup), 0


cfg = bench._cfg(Args, "hopper", "sac_ct", int(members))
trainer, sharding, params, like, build_s = bench._built(cfg)
row = {"mode": mode, "build_s": round(build_s, 2), **bench.provenance()}
first = {}
for key in (("init", None), ("warmup", cfg.train.warmup)):
    started = time.perf_counter()
    first[key[0]] = programs.lowered_program(trainer, key, like, params, sharding).compile()
    row[f"{key[0]}_lower_and_compile_s"] = round(time.perf_counter() - started, 2)
state = jax.block_until_ready(first["init"](params))
started = time.perf_counter()
state, _ = jax.block_until_ready(first["warmup"](state, params))
row["warmup_alone_s"] = round(time.perf_counter() - started, 3)

started = time.perf_counter()
lowered = programs.lowered_program(trainer, ("learn", cfg.eval.every), like, params, sharding)
row["learn_lower_s"] = round(time.perf_counter() - started, 2)
options = {"xla_gpu_autotune_level": 0} if level0 else None
pool = ThreadPoolExecutor(1)
started = time.perf_counter()
compile_done = pool.submit(lambda: (lowered.compile(compiler_options=options),
                                    time.perf_counter() - started)[1])
warmups = []
while not compile_done.done():
    if mode.startswith("busy") and len(warmups) < int(mode[4:].rstrip("0") or 10**9):
        began = time.perf_counter()
        state, _ = jax.block_until_ready(first["warmup"](state, params))
        warmups.append(time.perf_counter() - began)
        row.setdefault("warmups_ended_at_s", []).append(round(time.perf_counter() - started, 2))
    elif mode == "spin":
        sum(range(10_000))
    else:
        time.sleep(0.01)  # also `busyN`, once N warm-ups have run
row["learn_compile_s"] = round(compile_done.result(), 2)
row["warmups_beside"] = len(warmups)
row["warmup_beside_s"] = [round(seconds, 3) for seconds in warmups]
print(json.dumps(row), flush=True)
