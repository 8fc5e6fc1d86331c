# Session 7 (2026-12-13), commit 88d4833, run from the repository root after the wheel install line and
# `export CTJAX_COMMIT=88d4833 PYTHONUNBUFFERED=1`. Output files renamed on the way into
# experiments/results/bench/ (see its README).

# --- command 1 (510 s; NVIDIA H100 80GB HBM3, host CPU "Intel(R) Xeon(R) Processor", 16 cores; this machine
# was taken back after it): change 8 with and without overlap, each row a fresh process, then the curve.
# ov16-1, ov16-2, ov128 -> throughput-hopper-sac_ct-16-88d4833-1/-2, throughput-hopper-sac_ct-128-88d4833;
# seq16-1, seq16-2, seq128 -> change8-no-overlap-16-88d4833-1/-2, change8-no-overlap-128-88d4833;
# throughput-hopper-sac_ct.json (32, 8, 1) -> throughput-hopper-sac_ct-88d4833.json
S=$(date +%s); B="python3 experiments/bench.py"
f() { grep -v "Warn\|warn\|warp\|cuda_timer"; }
echo "== host: $(grep -m1 'model name' /proc/cpuinfo) cores $(nproc)"; nvidia-smi --query-gpu=name,driver_version --format=csv,noheader
row() { name=$1; shift; echo "== $name $(($(date +%s)-S)) s"; $B throughput --warmup 5000 --full-eval '' --name $name --out $OUT "$@" 2>&1 | f | grep '^{\|deadline' | python3 -c "
import json,sys
for l in sys.stdin:
    r=json.loads(l) if l.startswith('{') else print(l)
    if r: print({k:r[k] for k in ('members','overlap','compile_s','compile_wait_s','startup_s','init_s','warmup_member_steps_per_s','learn_ms_per_step','member_steps_per_s_learning','eval_s','peak_bytes_in_use')})"; }
row ov16-1 --members 16 --deadline $((S+400))
row seq16-1 --members 16 --no-overlap --deadline $((S+400))
row ov16-2 --members 16 --deadline $((S+400))
row seq16-2 --members 16 --no-overlap --deadline $((S+400))
row ov128 --members 128 --deadline $((S+420))
row seq128 --members 128 --no-overlap --deadline $((S+480))
echo "== sac_ct curve $(($(date +%s)-S)) s"
$B throughput --members 32,8,1 --full-eval '' --deadline $((S+520)) --out $OUT 2>&1 | f | grep '^{\|deadline' | cut -c1-300
echo "== done $(($(date +%s)-S)) s"

# --- command 2 (360 s; another NVIDIA H100 80GB HBM3 machine, host CPU "Intel(R) Xeon(R) Processor", 16
# cores): throughput-envs-sac_ct-16.json -> throughput-envs-sac_ct-16-88d4833.json,
# throughput-hopper-td3_ct.json (16, 128, 1, 8; 32 and 64 reached the deadline) -> throughput-hopper-td3_ct-88d4833.json
S=$(date +%s); B="python3 experiments/bench.py"
$B throughput --env walker,ant,cheetah --members 16 --full-eval '' --deadline $((S+200)) --name throughput-envs-sac_ct-16 --out $OUT
$B throughput --algo td3_ct --members 16,128,1,8,32,64 --full-eval '' --deadline $((S+330)) --out $OUT

# --- commands 3 and 4 (106 s and 57 s, the same machine as command 2, warm):
# throughput-hopper-td3_ct-2.json -> throughput-hopper-td3_ct-32-64-88d4833.json,
# throughput-hopper-sac_ct-64.json -> throughput-hopper-sac_ct-64-88d4833.json
S=$(date +%s); python3 experiments/bench.py throughput --algo td3_ct --members 32,64 --full-eval '' --deadline $((S+150)) --name throughput-hopper-td3_ct-2 --out $OUT
python3 experiments/bench.py throughput --members 64 --full-eval '' --name throughput-hopper-sac_ct-64 --out $OUT
