# Session 65 (2026-12-21): the main job at 275351f (change 11, the evaluation autotuned) beside
# 5c20c6c (the evaluation compiled without GEMM autotuning, change 11 reverted), on one
# machine: rows base, new, base. probe/base/ holds 275351f's `ctjax/`, made on the CPU machine
# with `mkdir -p probe/base && git archive 275351f ctjax | tar -x -C probe/base`; probe/ is
# ignored, so the device call names it in `carry`. Run from the repository root of 5c20c6c
# after the wheel install line; about 75 s a row. This is the loop that call 5 ran inline
# (NOTES, "Probe: the evaluation compiled without GEMM autotuning"), written as a file.
export PYTHONUNBUFFERED=1
for r in base new base; do
  if [ $r = base ]; then root=$PWD/probe/base c=275351f; else root=$PWD c=5c20c6c; fi
  echo "== $r"; rm -rf /tmp/xt /tmp/runs
  (cd $root && PYTHONPATH=/tmp/site:$root CTJAX_COMMIT=$c JAX_COMPILATION_CACHE_DIR=/tmp/xt \
    timeout 100 python3 -m ctjax.train env=hopper algo=sac_ct seeds=16 steps=200000 \
    stop_after=15000 out=/tmp/runs/cold 2>&1 | tr '\r' '\n' | grep "^ctjax:" | tail -2)
done
