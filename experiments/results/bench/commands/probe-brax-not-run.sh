# NOT RUN ON A GPU YET (sessions 15-17 got no machine). Written in session 15 (2026-12-17)
# for when too little device time was left for the hopper solver check (its 100k command
# beside this one): one command of about 330 s, the startup probe of sessions 9-10, each mode
# in a fresh process at 16 members, then ctjax SAC+c.t. at 16 members and Brax's own SAC
# beside it on the same card. Run from the repository root after the wheel install line and
# `export CTJAX_COMMIT=<commit> PYTHONUNBUFFERED=1`. Nothing here uses a compilation cache, so
# every compile is cold. Checked with `bash -n`; its probe script alone ran on the CPU machine
# in session 16 (`run` mode, 2 members).
S=$(date +%s); B="python3 experiments/bench.py"
P=experiments/results/bench/commands/startup-probe-not-run.py
f() { grep -v "Warn\|warn\|warp\|cuda_timer"; }
echo "== host: $(grep -m1 'model name' /proc/cpuinfo) cores $(nproc)"
nvidia-smi --query-gpu=name,driver_version --format=csv,noheader
for mode in alone run; do
  echo "== probe $mode $(($(date +%s)-S)) s"
  timeout 130 python3 $P $mode $OUT 16 2>&1 | f | tail -2
done
echo "== ctjax 16 $(($(date +%s)-S)) s"
$B throughput --members 16 --warmup 5000 --full-eval '' --deadline $((S+260)) --name ctjax-16 \
  --out $OUT 2>&1 | f | tail -2
echo "== brax $(($(date +%s)-S)) s"
$B brax --env hopper --deadline $((S+340)) --out $OUT 2>&1 | f | tail -3
echo "== done $(($(date +%s)-S)) s"
