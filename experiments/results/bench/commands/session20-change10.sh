# Session 20 (2026-12-17): change 10 (the scan carries MJX's persistent state only) beside
# 02de6bd, the commit before it. Before it, on the CPU machine:
#   mkdir -p probe/base && git archive 02de6bd ctjax experiments/bench.py | tar -x -C probe/base
# Run from the repository root after the wheel install line and
# `export CTJAX_COMMIT=<change 10's commit> PYTHONUNBUFFERED=1`. Every row is a fresh process
# with cold caches (bench.py sets no compilation cache); hopper SAC+c.t., 16 members, the
# 200k-run settings, 5000 warm-up steps, 5000-step chunks. `--deadline` is the time after which
# a row is not started. About 400 s. Prediction and results: NOTES, "Change 10".
S=$(date +%s)
f() { grep -v "Warn\|warn\|warp\|cuda_timer"; }
echo "== host: $(grep -m1 'model name' /proc/cpuinfo) cores $(nproc)"
nvidia-smi --query-gpu=name,driver_version --format=csv,noheader
show() { python3 -c "
import json,sys
for l in sys.stdin:
    r=json.loads(l) if l.startswith('{') else print(l.rstrip())
    if r: print({k:r.get(k) for k in ('program','lower_s','compile_s','compile_wait_s','startup_s','warmup_member_steps_per_s','learn_ms_per_step','member_steps_per_s_learning','state_bytes_per_member','peak_bytes_in_use')})"; }
new() { part=$1; name=$2; dl=$3; shift 3; echo "== $name $(($(date +%s)-S)) s"
  python3 experiments/bench.py $part --members 16 --warmup 5000 --name $name --out $OUT \
    --deadline $((S+dl)) "$@" 2>&1 | f | grep '^{\|deadline\|rror' | show; }
old() { part=$1; name=$2; dl=$3; shift 3; echo "== $name $(($(date +%s)-S)) s"
  PYTHONPATH=/tmp/site:$PWD/probe/base CTJAX_COMMIT=02de6bd python3 probe/base/experiments/bench.py \
    $part --members 16 --warmup 5000 --name $name --out $OUT --deadline $((S+dl)) "$@" 2>&1 | f \
    | grep '^{\|deadline\|rror' | show; }
new compile compile-new 20; old compile compile-old 120
new throughput throughput-new 220 --full-eval ''; old throughput throughput-old 300 --full-eval ''
old throughput throughput-old-r 380 --full-eval ''; new throughput throughput-new-r 460 --full-eval ''
echo "== done $(($(date +%s)-S)) s"
