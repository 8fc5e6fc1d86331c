# The change 6 command (H100, 2026-12-13), run from the repository root after the wheel install line and `export CTJAX_COMMIT=89fa425 PYTHONUNBUFFERED=1`.
# baseline_e454417/ holds `git archive e454417 ctjax`; variant_others0/ holds 89fa425's ctjax/ with run.compile_programs passing
# {"xla_gpu_autotune_level": "0"} to Lowered.compile for every program but the learning one.
S=$(date +%s); B="python3 experiments/bench.py"; D=$((S+500))
row() { name=$1; shift; echo "== $name $(($(date +%s)-S)) s"; env "$@" bash -c "$B throughput --members 16 --full-eval '' --deadline $D --name $name --out $OUT" 2>&1 | grep -v "Warn\|warn\|warp\|cuda_timer" | tail -4; }
row base1-e454417 PYTHONPATH=/tmp/site:$PWD/baseline_e454417 CTJAX_COMMIT=e454417
echo "== new1-timers $(($(date +%s)-S)) s"
TF_CPP_MIN_LOG_LEVEL=0 TF_CPP_VMODULE=gpu_compiler=1 $B throughput --members 16 --full-eval '' --deadline $D --name new1-timers --out $OUT > $OUT/timers.log 2>&1
grep -E "RunHloPasses for jit_|RunBackend for jit_" $OUT/timers.log | head -20; grep "member-steps\|compile" $OUT/timers.log | grep -v "I1\|I0\|W1\|W0" | tail -3
gzip -f $OUT/timers.log
row others0 PYTHONPATH=/tmp/site:$PWD/variant_others0 CTJAX_COMMIT=$CTJAX_COMMIT+others-autotune-0
row gemmany-off XLA_FLAGS=--xla_gpu_triton_gemm_any=false
row new2
echo "== compile part $(($(date +%s)-S)) s"
$B compile --members 16 --deadline $((S+510)) --out $OUT 2>&1 | grep -v "Warn\|warn\|warp\|cuda_timer" | tail -6
echo "== done $(($(date +%s)-S)) s"
