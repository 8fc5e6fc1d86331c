# Session 64 (2026-12-21): does the evaluation, compiled without GEMM autotuning, leave the
# run's wait after the first chunk? Rows named as arguments, in that order: `new` (the main job
# at the checkout), `eval0` (the main job with `commands/session64-evaluate-autotune-0.patch`,
# from probe/eval0/, made on the CPU machine with `git archive HEAD ctjax experiments/bench.py
# tests | tar -x -C probe/eval0 && git apply --directory=probe/eval0
# experiments/results/bench/commands/session64-evaluate-autotune-0.patch`; probe/ is ignored,
# so the device call names it in `carry`), `bench-new` / `bench-eval0` (a `bench.py
# throughput` row of each, with its per-program timeline, its learning step and a short
# evaluation's time) and `bench-level0` (every program at `--xla_gpu_autotune_level=0`: if
# autotuning is what waits for the running program, no program's wait follows a program's end).
# About 85 s per main-job row and 60 s per bench row: `bash session64-evaluate-autotune.sh new
# eval0 bench-new bench-eval0 bench-level0 new eval0` takes about 520 s. Run from the
# repository root after the wheel install line and `export CTJAX_COMMIT=<the checkout's
# commit> PYTHONUNBUFFERED=1`. Every row is a fresh process with an empty compilation cache;
# hopper SAC+c.t., 16 seeds, the 200k-run settings; main-job rows stop after 15000 steps (5000
# warm-up, two 5000-step learning chunks). Prediction and results: NOTES, "Probe: the
# evaluation compiled without GEMM autotuning".
S=$(date +%s)
f() { grep -v "Warn\|warn\|warp\|cuda_timer"; }
echo "== host: $(grep -m1 'model name' /proc/cpuinfo) cores $(nproc)"
nvidia-smi --query-gpu=name,driver_version --format=csv,noheader
train() { root=$1 commit=$2; rm -rf /tmp/xt /tmp/runs
  (cd $root && CTJAX_COMMIT=$commit JAX_COMPILATION_CACHE_DIR=/tmp/xt timeout 170 \
    python3 -m ctjax.train env=hopper algo=sac_ct seeds=16 steps=200000 stop_after=15000 \
    out=/tmp/runs/cold 2>&1 | f | tr '\r' '\n' | grep "^ctjax:" | tail -3); }
bench() { root=$1 commit=$2 flags=$3 name=$4
  PYTHONPATH=/tmp/site:$root CTJAX_COMMIT=$commit XLA_FLAGS=$flags timeout 120 \
    python3 $root/experiments/bench.py throughput --members 16 --warmup 5000 --full-eval '' \
    --name $name --out $OUT 2>&1 | f | grep '^{\|rror' | python3 -c "
import json,sys
for l in sys.stdin:
    r=json.loads(l) if l.startswith('{') else print(l.rstrip())
    if r: print({k:r.get(k) for k in ('compile_s','compile_wait_s','startup_s','learn_ms_per_step','eval_s','programs')})"; }
n=0
for row in "$@"; do n=$((n+1)); echo "== $row $(($(date +%s)-S)) s"
  case $row in
    new) train $PWD $CTJAX_COMMIT ;;
    eval0) train $PWD/probe/eval0 $CTJAX_COMMIT+eval0 ;;
    bench-new) bench $PWD $CTJAX_COMMIT "" bench-new-$n ;;
    bench-eval0) bench $PWD/probe/eval0 $CTJAX_COMMIT+eval0 "" bench-eval0-$n ;;
    bench-level0) bench $PWD $CTJAX_COMMIT --xla_gpu_autotune_level=0 bench-level0-$n ;;
  esac
done
echo "== done $(($(date +%s)-S)) s"
