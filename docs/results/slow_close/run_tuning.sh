#!/bin/bash
# Tuning (run in session 28 with the estimate-only close still the default; each arm's fields
# are given explicitly here so that the script means the same with the new defaults).
# 1. The probes (approach and close only, both arms) on the benchmark's tuning draws 0-99 and
#    the default scenario's tuning seeds 0-39 in both worlds; probe_diff.py lists the draws
#    whose commands differ (tuning/*_probe_diff.txt).
# 2. The closed loop on the 24 draws that differ. Today's close on them is
#    ../close_contact/tuning/gen_off/ (the same trial code; draws 3 and 26 rerun here gave
#    bit-identical trials, tuning/rerun_identity.txt); draw 67, which the 10 N stop did not
#    change, runs here.
# 3. The default scenario's one tuning seed that differs (realistic world, seed 2), both arms.
cd "$(dirname "$0")/../../.."
OUT=${OUT:-out/slow_close}
source docs/results/slow_close/arms.sh
probe_arms 0:100 tune_probe
for B in default realistic; do
  GEN=0 BASE=diagrams/$B.yaml probe_arms 0:40 ${B}_probe
done
S=3,16,26,28,29,33,34,38,39,41,52,54,56,63,64,67,71,78,80,85,89,92,95,96
.venv/bin/drake-hand generalize --seeds 3,26,67 --workers 2 --no-replays \
  --out $OUT/gen_tune_off_extra --scenario-text "$OFF" >> $OUT/gen_tune_off_extra.log 2>&1
.venv/bin/drake-hand generalize --seeds $S --workers 2 --no-replays --out $OUT/gen_tune_on \
  --scenario-text "$ON" >> $OUT/gen_tune_on.log 2>&1
for A in off on; do
  X=$(arm_fields $A)
  .venv/bin/drake-hand experiment --scenario diagrams/realistic.yaml --sensing proximity \
    --seeds 2:3 --workers 1 --no-replays --out $OUT/realistic_tune_$A --scenario-text "$X" \
    >> $OUT/realistic_tune_$A.log 2>&1
done
