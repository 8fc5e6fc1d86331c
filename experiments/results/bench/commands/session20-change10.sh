# Session 20 (2026-12-17): change 10 (the env state and the loop over a step's physics frames
# carry MJX's persistent state only, dbb8330) beside 02de6bd (before change 10) and ffc0730
# (its first half: the compact state between steps, Brax's own frame loop). Before it, on the
# CPU machine:
#   mkdir -p probe/base probe/mid
#   git archive 02de6bd ctjax experiments/bench.py | tar -x -C probe/base
#   git archive ffc0730 ctjax experiments/bench.py | tar -x -C probe/mid
# Run from the repository root after the wheel install line and
# `export CTJAX_COMMIT=dbb8330 PYTHONUNBUFFERED=1`. Every row is a fresh process with cold
# caches (bench.py sets no compilation cache); hopper SAC+c.t., 16 members, the 200k-run
# settings, 5000 warm-up steps, 5000-step chunks. `--deadline` is the time after which a
# throughput row is not started (the compile rows always run). About 550 s; with the argument
# `short`, four rows in about 280 s; with `wait`, the two codes' throughput rows only (the
# run's wait; 137 s in session 45). Prediction and results: NOTES, "Change 10".
S=$(date +%s)
f() { grep -v "Warn\|warn\|warp\|cuda_timer"; }
echo "== host: $(grep -m1 'model name' /proc/cpuinfo) cores $(nproc)"
nvidia-smi --query-gpu=name,driver_version --format=csv,noheader
show() { python3 -c "
import json,sys
for l in sys.stdin:
    r=json.loads(l) if l.startswith('{') else print(l.rstrip())
    if r: print({k:r.get(k) for k in ('program','lower_s','compile_s','compile_wait_s','startup_s','warmup_member_steps_per_s','learn_ms_per_step','member_steps_per_s_learning','state_bytes_per_member','peak_bytes_in_use')})"; }
# row CODE PART NAME DEADLINE [ARGS]: CODE is new (the checkout), mid or base (probe/).
row() { code=$1 part=$2 name=$3 dl=$4; shift 4; echo "== $code $name $(($(date +%s)-S)) s"
  case $code in
    new) root=$PWD commit=dbb8330 ;; mid) root=$PWD/probe/mid commit=ffc0730 ;;
    base) root=$PWD/probe/base commit=02de6bd ;;
  esac
  PYTHONPATH=/tmp/site:$root CTJAX_COMMIT=$commit python3 $root/experiments/bench.py $part \
    --members 16 --warmup 5000 --name $name --out $OUT --deadline $((S+dl)) "$@" 2>&1 | f \
    | grep '^{\|deadline\|rror' | show; }
if [ "$1" = short ]; then  # when too little device time is left for all rows (about 280 s)
  row new compile compile-new 0; row base compile compile-base 0
  row new throughput throughput-new 200 --full-eval ''
  row base throughput throughput-base 260 --full-eval ''
elif [ "$1" = wait ]; then  # less still: a run's wait and step for each code
  row new throughput throughput-new 60 --full-eval ''
  row base throughput throughput-base 150 --full-eval ''
else
  row new compile compile-new 0; row base compile compile-base 0; row mid compile compile-mid 0
  row new throughput throughput-new 300 --full-eval ''
  row base throughput throughput-base 360 --full-eval ''
  row mid throughput throughput-mid 420 --full-eval ''
  row base throughput throughput-base-r 480 --full-eval ''
  row new throughput throughput-new-r 540 --full-eval ''
fi
echo "== done $(($(date +%s)-S)) s"
