#!/bin/bash
# The tuning draws 0-99 where the slower close differs (probe_diff.py on both arms' probes).
# Today's close on them is ../close_contact/tuning/gen_off/ (the same trial code; draw 67,
# which the 10 N stop did not change, and draws 3 and 26 as a check that the reruns are the
# same trials, run here).
cd "$(dirname "$0")/../../.."
S=3,16,26,28,29,33,34,38,39,41,52,54,56,63,64,67,71,78,80,85,89,92,95,96
OUT=${OUT:-out/slow_close}
.venv/bin/drake-hand generalize --seeds 3,26,67 --workers 2 --no-replays \
  --out $OUT/gen_tune_off_extra >> $OUT/gen_tune_off_extra.log 2>&1
.venv/bin/drake-hand generalize --seeds $S --workers 2 --no-replays --out $OUT/gen_tune_on \
  --scenario-text "{controller: {close_contact_tension: 4.0, close_rate: 0.1}}" \
  >> $OUT/gen_tune_on.log 2>&1
# The default scenario's tuning seed the slower close changes (realistic world, seed 2).
for A in off on; do
  X=$([ $A = on ] && echo '{controller: {close_contact_tension: 4.0, close_rate: 0.1}}' || echo '{}')
  .venv/bin/drake-hand experiment --scenario diagrams/realistic.yaml --sensing proximity \
    --seeds 2:3 --workers 1 --no-replays --out $OUT/realistic_tune_$A --scenario-text "$X" \
    >> $OUT/realistic_tune_$A.log 2>&1
done
