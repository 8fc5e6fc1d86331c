# Session 46 (2026-12-19): where a cold run's wait goes. The learning programs' compile alone
# (to place the host beside earlier ones), then `bench.py throughput` rows with their
# per-program timeline (`programs`, a553511): three at the checkout and one with XLA's fusion
# autotuner off. Run from the repository root after the wheel install line and
# `export CTJAX_COMMIT=<the checkout's commit> PYTHONUNBUFFERED=1`. Every row is a fresh
# process with cold caches; hopper SAC+c.t., 16 members, the 200k-run settings, 5000 warm-up
# steps, 5000-step chunks. About 330 s. Prediction and results: NOTES, "Next: where a cold
# run's wait goes".
S=$(date +%s)
f() { grep -v "Warn\|warn\|warp\|cuda_timer"; }
echo "== host: $(grep -m1 'model name' /proc/cpuinfo) cores $(nproc)"
nvidia-smi --query-gpu=name,driver_version --format=csv,noheader
show() { python3 -c "
import json,sys
for l in sys.stdin:
    r=json.loads(l) if l.startswith('{') else print(l.rstrip())
    if r: print({k:r.get(k) for k in ('program','lower_s','compile_s','compile_wait_s','startup_s','learn_ms_per_step','programs')})"; }
row() { part=$1 name=$2; shift 2; echo "== $name $(($(date +%s)-S)) s ${XLA_FLAGS:-}"
  python3 experiments/bench.py $part --members 16 --warmup 5000 --name $name --out $OUT \
    "$@" 2>&1 | f | grep '^{\|deadline\|rror' | show; }
row compile compile-alone
row throughput timeline-1 --full-eval ''
row throughput timeline-2 --full-eval ''
XLA_FLAGS=--xla_gpu_experimental_enable_fusion_autotuner=false \
  row throughput timeline-fusion-off --full-eval ''
row throughput timeline-3 --full-eval ''
echo "== done $(($(date +%s)-S)) s"
