# NOT RUN YET (sessions 8 to 12 had no machine for it): the GPU check of change 9, d1a7f7a beside f1d9d84,
# with the prediction in NOTES.md (change 9). Before it, on the CPU machine:
#   mkdir -p probe/base && git archive f1d9d84 ctjax experiments/bench.py | tar -x -C probe/base
# then run it from the repository root after the wheel install line and
# `export CTJAX_COMMIT=<the commit under test> PYTHONUNBUFFERED=1` (each row a fresh process;
# raise the deadlines S+110 to S+400 for all four rows in one 10-minute command).
S=$(date +%s)
f() { grep -v "Warn\|warn\|warp\|cuda_timer"; }
echo "== host: $(grep -m1 'model name' /proc/cpuinfo) cores $(nproc)"; nvidia-smi --query-gpu=name,driver_version --format=csv,noheader
show() { python3 -c "
import json,sys
for l in sys.stdin:
    r=json.loads(l) if l.startswith('{') else print(l.rstrip())
    if r: print({k:r.get(k) for k in ('members','compile_s','compile_wait_s','startup_s','warmup_member_steps_per_s','learn_ms_per_step','member_steps_per_s_learning','eval_s','peak_bytes_in_use')})"; }
new() { name=$1; shift; echo "== $name $(($(date +%s)-S)) s"; python3 experiments/bench.py throughput --warmup 5000 --full-eval '' --name $name --out $OUT --deadline $((S+110)) "$@" 2>&1 | f | grep '^{\|deadline\|rror' | show; }
old() { name=$1; shift; echo "== $name $(($(date +%s)-S)) s"; PYTHONPATH=/tmp/site:$PWD/probe/base CTJAX_COMMIT=f1d9d84 python3 probe/base/experiments/bench.py throughput --warmup 5000 --chunk 5000 --full-eval '' --name $name --out $OUT --deadline $((S+110)) "$@" 2>&1 | f | grep '^{\|deadline\|rror' | show; }
new new-128 --members 128; old old-128 --members 128
new new-16 --members 16; old old-16 --members 16
echo "== done $(($(date +%s)-S)) s"
