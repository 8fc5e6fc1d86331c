# Session 48 (2026-12-20): the main job's compile wait, cold, with change 11 (the checkout: the
# first evaluation runs behind the next chunk while its program compiles) and before it
# (b78f352, from probe/base/, made on the CPU machine with
# `git archive b78f352 ctjax | tar -x -C probe/base`; probe/ is ignored, so the device call names
# it in `carry`), alternating, then the learning program's
# compile alone (to place the host beside earlier ones; left out with the argument `short`).
# Run from the repository root after the wheel install line and
# `export CTJAX_COMMIT=<the checkout's commit> PYTHONUNBUFFERED=1`. Every row is a fresh
# process with an empty compilation cache; hopper SAC+c.t., 16 seeds, the 200k-run settings,
# stopped after 15000 steps (5000 warm-up, two 5000-step learning chunks: with stop_after=10000
# the first chunk's end is the stop, where the run evaluates in step). About 500 s, `short`
# about 420 s. Prediction and results: NOTES, "Change 11".
S=$(date +%s)
f() { grep -v "Warn\|warn\|warp\|cuda_timer"; }
echo "== host: $(grep -m1 'model name' /proc/cpuinfo) cores $(nproc)"
nvidia-smi --query-gpu=name,driver_version --format=csv,noheader
train() { root=$1 commit=$2; echo "== train $commit $(($(date +%s)-S)) s"; rm -rf /tmp/xt /tmp/runs
  (cd $root && CTJAX_COMMIT=$commit JAX_COMPILATION_CACHE_DIR=/tmp/xt timeout 170 \
    python3 -m ctjax.train env=hopper algo=sac_ct seeds=16 steps=200000 stop_after=15000 \
    out=/tmp/runs/cold 2>&1 | f | tr '\r' '\n' | grep "^ctjax:" | tail -3); }
train $PWD $CTJAX_COMMIT
train $PWD/probe/base b78f352
train $PWD $CTJAX_COMMIT
train $PWD/probe/base b78f352
[ "$1" = short ] || { echo "== the learning program alone $(($(date +%s)-S)) s"
  python3 experiments/bench.py compile --members 16 --name compile-alone \
    --out $OUT 2>&1 | f | tail -1; }
echo "== done $(($(date +%s)-S)) s"
