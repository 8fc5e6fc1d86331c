"""Where a run's startup goes, thread by thread and XLA pass by pass. Written in session 10,
tested on the CPU machine (2 members); first ran on a GPU in session 18 (2026-12-17, one
NVIDIA H200, commit a5f452c, as `commands/startup-probe-not-run.py` inside
`session18-probe-brax.sh`; renamed after the run; results
`startup-probe-{alone,run}-a5f452c-h200.json`, NOTES "Session 18").

    python experiments/results/bench/commands/startup-probe.py MODE OUT [MEMBERS]

from the repository root, after the wheel install line. MODE ``alone``: the learning program
lowered and compiled with nothing beside it, under jax.profiler (no Python tracer); its
perfetto trace is summed into the top events and the spans over 0.5 s. MODE ``run``: the
run's order up to the evaluation ready, without the profiler (a traced warm-up records every
kernel and runs out of memory). Both sample every thread's CPU time from /proc every 0.25 s:
"main" is the main thread, "compileN" the pool thread of the N-th program lowered, the rest
by their names (XLA's own threads show as "python"). Writes OUT/passes-MODE.json. The
question: whether the lowering and the compiles share this host's cores or queue on one.
"""
import collections, glob, gzip, json, os, sys, threading, time
sys.path.insert(0, os.getcwd()); sys.path.insert(0, os.path.join(os.getcwd(), "experiments"))
import jax
from ctjax import programs
import bench

mode, out, members = sys.argv[1], sys.argv[2], int(sys.argv[3]) if len(sys.argv) > 3 else 16
tick = os.sysconf("SC_CLK_TCK")
samples, stop = [], threading.Event()
T0 = time.perf_counter()

def sample():
    while not stop.is_set():
        now = round(time.perf_counter() - T0, 2)
        for tid in os.listdir("/proc/self/task"):
            try:
                stat = open(f"/proc/self/task/{tid}/stat").read()
            except OSError:
                continue
            name = stat[stat.index("(") + 1:stat.rindex(")")]
            f = stat[stat.rindex(")") + 2:].split()
            samples.append((now, int(tid), name, (int(f[11]) + int(f[12])) / tick))
        time.sleep(0.25)

threading.Thread(target=sample, daemon=True).start()
labels = {threading.get_native_id(): "main"}
_compiled_at = programs._compiled_at
def labelled(lowered, after=None):
    labels[threading.get_native_id()] = f"compile{len(names)}"  # in lowering order
    names.append(round(time.perf_counter() - T0, 2))
    return _compiled_at(lowered, after)
names = []
programs._compiled_at = labelled
args = type("A", (), {"steps": 200000, "warmup": 5000, "devices": 0})()
cfg = bench._cfg(args, "hopper", "sac_ct", members)
trainer, sharding, params, like, build_s = bench._built(cfg)
marks = {"built": time.perf_counter() - T0}
opts = jax.profiler.ProfileOptions(); opts.python_tracer_level = 0
trace_dir = os.path.join(out, f"trace-{mode}")
if mode == "alone":  # a traced run would record every kernel of the warm-up
    jax.profiler.start_trace(trace_dir, create_perfetto_trace=True, profiler_options=opts)
    lowered = programs.lowered_program(trainer, ("learn", 5000), like, params, sharding)
    marks["lowered"] = time.perf_counter() - T0
    lowered.compile()
    marks["learn_ready"] = time.perf_counter() - T0
    jax.profiler.stop_trace()
else:
    keys = bench._program_keys(cfg, 5000)
    compiling = programs.Compiling(trainer, keys, like, params, sharding, {})
    marks["lowered"] = time.perf_counter() - T0
    state = compiling.get(("init", None))(params)
    marks["init_ready"] = time.perf_counter() - T0
    state, _ = compiling.get(("warmup", 5000))(state, params)
    marks["warmup_dispatched"] = time.perf_counter() - T0
    jax.block_until_ready(state)
    marks["warmup_done"] = time.perf_counter() - T0
    learn = compiling.get(("learn", 5000))
    marks["learn_ready"] = time.perf_counter() - T0
    compiling.get(("evaluate", None))
    marks["evaluate_ready"] = time.perf_counter() - T0
stop.set()
marks = {k: round(v, 2) for k, v in marks.items()}
print(mode, marks, flush=True)

paths = glob.glob(f"{trace_dir}/**/perfetto_trace.json.gz", recursive=True)
events = json.load(gzip.open(paths[0])) if paths else []
events = events["traceEvents"] if isinstance(events, dict) else events
threads = {e["tid"]: e["args"]["name"] for e in events
           if e.get("ph") == "M" and e.get("name") == "thread_name"}
total, count, where = collections.Counter(), collections.Counter(), {}
for e in events:
    if e.get("ph") == "X":
        total[e["name"]] += e.get("dur", 0); count[e["name"]] += 1
        where.setdefault(e["name"], threads.get(e.get("tid"), str(e.get("tid"))))
top = [{"name": n[:160], "s": round(t / 1e6, 3), "count": count[n], "thread": where[n]}
       for n, t in total.most_common(150)]
spans = [{"name": e["name"][:160], "start": round(e["ts"] / 1e6, 3), "s": round(e["dur"] / 1e6, 3),
          "thread": threads.get(e.get("tid"), str(e.get("tid")))}
         for e in events if e.get("ph") == "X" and e.get("dur", 0) > 5e5]
# busy cores per thread name per 1 s, from the /proc samples
last, busy = {}, collections.defaultdict(float)
for now, tid, name, cpu in samples:
    if tid in last:
        busy[(int(now), labels.get(tid, name.rstrip("0123456789-_ ")))] += cpu - last[tid]
    last[tid] = cpu
timeline = collections.defaultdict(dict)
for (second, name), cpu in sorted(busy.items()):
    if cpu > 0.05:
        timeline[second][name] = round(cpu, 2)
json.dump({"mode": mode, "members": members, "marks": marks, "build_s": round(build_s, 2),
           "devices": str(jax.devices()), "top": top, "long_spans": spans,
           "busy_cores_by_thread": timeline,
           "compile_threads_started": names, "order": [str(k) for k in programs.in_lowering_order(
               bench._program_keys(cfg, 5000))]}, open(os.path.join(out, f"passes-{mode}.json"), "w"), indent=1)
os.system(f"rm -rf {trace_dir}")
