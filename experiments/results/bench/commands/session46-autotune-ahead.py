"""Probe (session 46): does compiling the learning program without physics first (the same
networks, buffer and c.t. stages) take its GEMM autotuning off the real learning program's
compile? Modes: alone | ahead-seq | ahead-par. One JSON line per mode."""
import json, sys, time
from concurrent.futures import ThreadPoolExecutor
sys.path.insert(0, "experiments")
import bench
from ctjax import envs, programs, train

mode = sys.argv[1]
class Args: steps = 200_000; warmup = 5000; devices = 0
cfg = bench._cfg(Args, "hopper", "sac_ct", 16)
trainer, sharding, params, like, build_s = bench._built(cfg)
env = envs.make_env(cfg.env, cfg.physics.iterations, cfg.physics.ls_iterations,
                    cfg.physics.episode_length)
frozen = train.make_trainer(cfg, bench._frozen_env(env))
key = ("learn", cfg.eval.every)
row, t0 = {"mode": mode}, time.perf_counter()
if mode == "ahead-seq":
    t = time.perf_counter()
    lowered = programs.lowered_program(frozen, key, like, params, sharding)
    row["frozen_lower_s"] = time.perf_counter() - t
    t = time.perf_counter(); lowered.compile(); row["frozen_compile_s"] = time.perf_counter() - t
pool = ThreadPoolExecutor(2)
if mode == "ahead-par":
    t = time.perf_counter()
    lowered = programs.lowered_program(frozen, key, like, params, sharding)
    row["frozen_lower_s"] = time.perf_counter() - t
    frozen_done = pool.submit(lambda: (lowered.compile(), time.perf_counter() - t0)[1])
t = time.perf_counter()
learn = programs.lowered_program(trainer, key, like, params, sharding)
row["learn_lower_s"] = time.perf_counter() - t
t = time.perf_counter()
pool.submit(learn.compile).result()
row["learn_compile_s"] = time.perf_counter() - t
row["learn_compiled_at_s"] = time.perf_counter() - t0
if mode == "ahead-par":
    row["frozen_compiled_at_s"] = frozen_done.result()
print(json.dumps({k: round(v, 2) if isinstance(v, float) else v for k, v in row.items()}))
