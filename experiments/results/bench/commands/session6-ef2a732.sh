# Two commands on one NVIDIA H200 (host CPU "Intel(R) Xeon(R) Processor", 16 cores), 2026-12-13, run from the
# repository root at ef2a732 after the wheel install line and `export CTJAX_COMMIT=ef2a732 PYTHONUNBUFFERED=1`.
# variant_twin/ held ef2a732's ctjax/ with networks.TwinCritic as one MLP under nn.vmap (change 7, NOTES.md);
# variant_others0/ held ef2a732's ctjax/ with run.compile_programs passing {"xla_gpu_autotune_level": "0"} to
# Lowered.compile for every program but the learning one.
# Output files renamed on the way into experiments/results/bench/ (see its README).

# --- command 1 (367 s): base16-ef2a732.json, twin16.json, brax-sac-hopper.json; the curve part hit its deadline
S=$(date +%s); B="python3 experiments/bench.py"
f() { grep -v "Warn\|warn\|warp\|cuda_timer"; }
echo "== host: $(grep -m1 'model name' /proc/cpuinfo) cores $(nproc)"; nvidia-smi --query-gpu=name,driver_version --format=csv,noheader
row() { name=$1; shift; echo "== $name $(($(date +%s)-S)) s"; env "$@" bash -c "$B throughput --members 16 --full-eval '' --deadline $((S+100)) --name $name --out $OUT" 2>&1 | f | tail -3; }
row base16-ef2a732
row twin16 PYTHONPATH=/tmp/site:$PWD/variant_twin CTJAX_COMMIT=ef2a732+twin-vmap
echo "== brax $(($(date +%s)-S)) s"
$B brax --env hopper --deadline $((S+160)) --out $OUT 2>&1 | f | tail -4
echo "== sac_ct curve $(($(date +%s)-S)) s"
$B throughput --members 1,8,32,64,128 --full-eval 128 --deadline $((S+300)) --out $OUT 2>&1 | f | tail -14
echo "== done $(($(date +%s)-S)) s"

# --- command 2 (185 s, the same machine, warm, right after): others0-16.json, throughput-hopper-sac_ct.json
S=$(date +%s); B="python3 experiments/bench.py"
f() { grep -v "Warn\|warn\|warp\|cuda_timer"; }
echo "== host: $(grep -m1 'model name' /proc/cpuinfo) cores $(nproc)"
echo "== others0 $(($(date +%s)-S)) s"
PYTHONPATH=/tmp/site:$PWD/variant_others0 CTJAX_COMMIT=ef2a732+others-autotune-0 $B throughput --members 16 --full-eval '' --name others0-16 --out $OUT 2>&1 | f | tail -2
echo "== curve $(($(date +%s)-S)) s"
$B throughput --members 64,128 --full-eval '' --deadline $((S+150)) --out $OUT 2>&1 | f | tail -3
echo "== done $(($(date +%s)-S)) s"
