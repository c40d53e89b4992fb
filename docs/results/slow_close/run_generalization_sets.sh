#!/bin/bash
# The README's reported sets under the new default (plan.md, "The reported sets under the new
# default"): after probe_generalization_sets.sh, the closed loop in both arms, here, on the
# generalization draws of 10000-10179 that differ, then on the default scenario's two reported
# trials that differ (reported_sets/: nominal 10006, realistic 10028). New close first.
cd "$(dirname "$0")/../../.."
OUT=${OUT:-out/slow_close}
source docs/results/slow_close/arms.sh
S=$(tail -2 $OUT/gen_sets_probe_diff.txt | head -1 | sed 's/.*differ: //')
for A in on off; do
  X=$([ $A = on ] && echo "$ON" || echo "$OFF")
  .venv/bin/drake-hand generalize --seeds $S --workers 2 --no-replays --out $OUT/gen_sets_$A \
    --scenario-text "$X" >> $OUT/gen_sets_$A.log 2>&1
done
for A in on off; do
  X=$([ $A = on ] && echo "$ON" || echo "$OFF")
  .venv/bin/drake-hand experiment --sensing proximity --seeds 10006:10007 --workers 1 \
    --no-replays --out $OUT/nominal_10006_$A --scenario-text "$X" \
    >> $OUT/nominal_10006_$A.log 2>&1 &
  .venv/bin/drake-hand experiment --scenario diagrams/realistic.yaml --sensing proximity \
    --seeds 10028:10029 --workers 1 --no-replays --out $OUT/realistic_10028_$A \
    --scenario-text "$X" >> $OUT/realistic_10028_$A.log 2>&1
  wait
done
