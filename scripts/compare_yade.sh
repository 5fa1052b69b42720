#!/usr/bin/env bash
# erosim against the paper's engine (YADE-LBM, HydrodynamicsLawLBM) on the same assemblies.
#
#   scripts/compare_yade.sh [--free] [OUT]      (default OUT: out/yade_compare)
#
# Installs YADE (Debian package `yade`) if it is missing, builds erosim, then on the small
# case of issue 28 (L = H = 6 mm, ΔP = 0.1 Pa, the paper's gradient):
#   * discs held: the harness's ramp at RadFactor 1.0, 0.8 and 0.6 in YADE, the same ramp
#     with `erosim yade held` on each export (the engine-compatible coupling, then erosim's
#     own model): per-disc force, torque, total F_x, flow rate;
#   * with --free: 1 s of free runs at RadFactor 0.6, C/d = 0.152 and 1.52 N/m, ΔP as a step
#     and as a ramp, packings (SEED) 1-3, in YADE and with `erosim yade free` on each export,
#     then the table of scripts/yade_table.py (about 40 min of YADE on one core).
# Every harness run is kept in OUT (finished ones are not rerun).
set -euo pipefail
cd "$(dirname "$0")/.."
FREE=0
if [ "${1:-}" = "--free" ]; then FREE=1; shift; fi
OUT=${1:-out/yade_compare}
HARNESS=../shared/yade/hole_erosion.py
[ -f "$HARNESS" ] || { echo "no $HARNESS (the harness ships in shared/yade/)" >&2; exit 2; }
if ! command -v yade >/dev/null; then
  echo "installing YADE (apt-get install yade) ..."
  apt-get update -qq && apt-get install -y -qq yade >/dev/null
fi
cargo build --release -q
EROSIM=$PWD/target/release/erosim
mkdir -p "$OUT"
SMALL="L=0.006 H=0.006 DP=0.1"
harness() { # NAME KEY=VALUE...
  local name=$1; shift
  if [ ! -f "$OUT/$name/done" ]; then
    echo "YADE: $name ($*)"
    rm -rf "${OUT:?}/$name"
    yade -j1 -n -x "$HARNESS" "$OUT/$name" "$@" > "$OUT/$name.log" 2>&1
    touch "$OUT/$name/done"
  fi
}
echo "== discs held (the harness's ramp, then the forces) =="
for rf in 1.0 0.8 0.6; do
  harness held_rf$rf $SMALL RADFACTOR=$rf LBSTEPS=0 SAVE=velXY ITERSAVE=1829
  grep "RESULT time_per_LB_step" "$OUT/held_rf$rf.log" | sed "s/^/  YADE RadFactor $rf: /"
  "$EROSIM" yade held "$OUT/held_rf$rf" | sed "s/^/  /"
  "$EROSIM" yade held "$OUT/held_rf$rf" --model erosim | grep -v "^export" | sed "s/^/  /"
done
if [ $FREE = 1 ]; then
  echo "== discs free (1 s, RadFactor 0.6) =="
  for mode in step ramp; do
    if [ $mode = step ]; then keys="RAMP=0 HOLD=0 LBSTEPS=15091"; else keys="RAMP=-1 HOLD=0 LBSTEPS=13262"; fi
    for cd in 0.152 1.52; do
      for seed in 1 2 3; do
        name=free_rf0.6_${mode}_cd${cd}_s$seed
        harness $name $SMALL RADFACTOR=0.6 CD=$cd SEED=$seed SAMPLES=50 MAXWALL=5000 $keys
        [ -f "$OUT/$name/erosim_engine/free.csv" ] || "$EROSIM" yade free "$OUT/$name" -q | head -1
      done
    done
  done
  python3 scripts/yade_table.py "$OUT"/free_rf0.6_*
fi
