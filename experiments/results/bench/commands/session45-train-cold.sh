# Session 45 (2026-12-19): the main job's own compile wait, cold, for the code after change 10
# (the checkout; its `ctjax/` is dbb8330's but for one docstring) and before it (02de6bd, from
# probe/base/, made on the CPU machine with
# `git archive 02de6bd ctjax experiments/bench.py | tar -x -C probe/base`), then the learning
# program's compile alone, to place the host beside the earlier ones. Run from the repository
# root after the wheel install line and
# `export CTJAX_COMMIT=<the checkout's commit> PYTHONUNBUFFERED=1`. Every row is a fresh
# process with an empty compilation cache; hopper SAC+c.t., 16 seeds, the 200k-run settings,
# stopped after 10000 steps (5000 warm-up, one 5000-step learning chunk). About 300 s.
# Results: NOTES, "Change 10".
S=$(date +%s)
f() { grep -v "Warn\|warn\|warp\|cuda_timer"; }
echo "== host: $(grep -m1 'model name' /proc/cpuinfo) cores $(nproc)"
nvidia-smi --query-gpu=name,driver_version --format=csv,noheader
train() { root=$1 commit=$2; echo "== train $commit $(($(date +%s)-S)) s"; rm -rf /tmp/xt /tmp/runs
  (cd $root && CTJAX_COMMIT=$commit JAX_COMPILATION_CACHE_DIR=/tmp/xt timeout 170 \
    python3 -m ctjax.train env=hopper algo=sac_ct seeds=16 steps=200000 stop_after=10000 \
    out=/tmp/runs/cold 2>&1 | f | tr '\r' '\n' | grep "^ctjax:" | tail -4); }
train $PWD $CTJAX_COMMIT
train $PWD/probe/base 02de6bd
train $PWD $CTJAX_COMMIT
echo "== the learning program alone $(($(date +%s)-S)) s"
python3 experiments/bench.py compile --members 16 --name compile-alone \
  --out $OUT 2>&1 | f | tail -1
echo "== done $(($(date +%s)-S)) s"
