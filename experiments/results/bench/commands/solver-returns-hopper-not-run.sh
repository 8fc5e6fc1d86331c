# NOT RUN ON A GPU YET (session 14 got no machine): hopper SAC at 200k steps with the solver at
# (2, 6) and at (1, 4), the two runs side by side on one GPU (two processes), then each run's
# policies evaluated under the model's own (4, 50) and the other setting with
# experiments/solver_returns.py (NOTES, "Hopper at (1, 4) against (2, 6)"). About 1,100 s of
# commands on one warm machine; the run directories live in runs/ (ignored, so kept between
# the commands of one machine). Run from the repository root after the wheel install line and
# `export CTJAX_COMMIT=<commit> PYTHONUNBUFFERED=1`, as `bash THIS 1`, then at once `bash THIS 2`
# (and `bash THIS 2` again if a run is still unfinished). Tested on the CPU machine with tiny
# settings (2 members, 1200 steps).
S=$(date +%s)
export XLA_PYTHON_CLIENT_MEM_FRACTION=0.3  # two processes share the card
C="env=hopper algo=sac seeds=8 steps=200000 eval.every=20000 checkpoint.every=20000 checkpoint.keep=1"
other() { [ $1 = 1x4 ] && echo 2x6 || echo 1x4; }
evaluated() {  # $1: setting, $2: the latest time to start, $3: the command's limit
  if [ -f runs/hopper-sac-$1/summary.json ] && [ ! -f runs/solver-returns-hopper-sac-$1.json ] \
      && [ $(($(date +%s)-S)) -lt $2 ]; then
    timeout $(($3-($(date +%s)-S))) python3 experiments/solver_returns.py runs/hopper-sac-$1 \
      --settings xml,$(other $1),$1 --out runs/solver-returns-hopper-sac-$1.json 2>&1 | grep -v "Warn\|warn"
    echo "== $1 evaluated at $(($(date +%s)-S)) s"
  fi
}
mkdir -p runs
for s in 2x6 1x4; do
  ( d=runs/hopper-sac-$s
    if [ "$1" = 1 ]; then R="$C physics.iterations=${s%x*} physics.ls_iterations=${s#*x} out=$d"
    else R="resume=$d"; fi
    if [ ! -f $d/summary.json ]; then
      timeout -s KILL $((540-($(date +%s)-S))) python3 -m ctjax.train $R > $OUT/run-$s-$1.log 2>&1
      echo "== $s exit $? at $(($(date +%s)-S)) s"
      tr '\r' '\n' < $OUT/run-$s-$1.log | grep -v "^$\|Warn\|warn" | tail -3
    fi
    evaluated $s 480 585 ) &
done
wait
for s in 2x6 1x4; do
  d=runs/hopper-sac-$s; mkdir -p $OUT/$s; cp $d/*.json $d/*.csv $OUT/$s/ 2>/dev/null; ls $d/checkpoints
done
cp runs/solver-returns-*.json $OUT/ 2>/dev/null; echo "== end $(($(date +%s)-S)) s"
