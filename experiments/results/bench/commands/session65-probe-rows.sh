# Session 65 (2026-12-21): main-job and bench rows of the checkout against a probe tree, on one
# machine, in the order named: `new` (the main job at the checkout), `bench-new` (a `bench.py
# throughput` row with its per-program timeline, learning step, short evaluation and peak
# memory), and for a probe tree probe/NAME/ (the checkout's `ctjax experiments/bench.py tests`
# with a patch applied, made on the CPU machine as the probe's NOTES section says; probe/ is
# ignored, so the device call names it in `carry`) the rows `NAME` and `bench-NAME`. For
# "Probe: the learning program at level 1 beside the untuned evaluation": `bash
# session65-probe-rows.sh new learn1 bench-new bench-learn1 new learn1 bench-new bench-learn1
# new learn1` (about 600 s; 85 s per main-job row, 60 s per bench row). Run from the repository
# root after the wheel install line and `export CTJAX_COMMIT=<the checkout's commit>
# PYTHONUNBUFFERED=1`. Every row is a fresh process with an empty compilation cache; hopper
# SAC+c.t., 16 seeds, the 200k-run settings; main-job rows stop after 15000 steps (5000
# warm-up, two 5000-step learning chunks).
S=$(date +%s)
quiet() { grep -v "Warn\|warn\|warp\|cuda_timer"; }
echo "== host: $(grep -m1 'model name' /proc/cpuinfo) cores $(nproc)"
nvidia-smi --query-gpu=name,driver_version --format=csv,noheader
main_job() { rm -rf /tmp/xt /tmp/runs
  (cd $1 && CTJAX_COMMIT=$2 JAX_COMPILATION_CACHE_DIR=/tmp/xt timeout 170 \
    python3 -m ctjax.train env=hopper algo=sac_ct seeds=16 steps=200000 stop_after=15000 \
    out=/tmp/runs/cold 2>&1 | quiet | tr '\r' '\n' | grep "^ctjax:" | tail -2); }
bench_row() { PYTHONPATH=/tmp/site:$1 CTJAX_COMMIT=$2 timeout 120 \
    python3 $1/experiments/bench.py throughput --members 16 --warmup 5000 --full-eval '' \
    --name $3 --out $OUT 2>&1 | quiet | grep '^{\|rror' | python3 -c "
import json, sys
for line in sys.stdin:
    row = json.loads(line) if line.startswith('{') else print(line.rstrip())
    if row:
        print({k: row.get(k) for k in ('compile_s', 'compile_wait_s', 'learn_ms_per_step',
                                       'eval_s', 'peak_bytes_in_use', 'programs')})"; }
n=0
for row in "$@"; do n=$((n+1)); echo "== $row $(($(date +%s)-S)) s"
  case $row in
    new) main_job $PWD $CTJAX_COMMIT ;;
    bench-new) bench_row $PWD $CTJAX_COMMIT bench-new-$n ;;
    bench-*) bench_row $PWD/probe/${row#bench-} $CTJAX_COMMIT+${row#bench-} $row-$n ;;
    *) main_job $PWD/probe/$row $CTJAX_COMMIT+$row ;;
  esac
done
echo "== done $(($(date +%s)-S)) s"
