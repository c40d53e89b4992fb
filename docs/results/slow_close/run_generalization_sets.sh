#!/bin/bash
# The README's reported sets under the new default (plan.md, "The reported sets under the new
# default"): after probe_generalization_sets.sh, the closed loop in both arms, here, on the
# generalization draws of 10000-10179 that differ, then on the default scenario's two reported
# trials that differ (reported_sets/: nominal 10006, realistic 10028). New close first. Then the
# pairing: the recorded trials of the differing draws (gathered in $OUT/gen_sets_recorded/)
# against their rerun (recorded_vs_rerun.txt), and the two arms draw by draw (by_draw.txt) and
# paired (compare.txt, compare.json).
cd "$(dirname "$0")/../../.."
OUT=${OUT:-out/slow_close}
source docs/results/slow_close/arms.sh
S=$(differing_draws gen_sets_probe)
for A in on off; do
  X=$(arm_fields $A)
  .venv/bin/drake-hand generalize --seeds $S --workers 2 --no-replays --out $OUT/gen_sets_$A \
    --scenario-text "$X" >> $OUT/gen_sets_$A.log 2>&1
done
for A in on off; do
  X=$(arm_fields $A)
  .venv/bin/drake-hand experiment --sensing proximity --seeds 10006:10007 --workers 1 \
    --no-replays --out $OUT/nominal_10006_$A --scenario-text "$X" \
    >> $OUT/nominal_10006_$A.log 2>&1 &
  .venv/bin/drake-hand experiment --scenario diagrams/realistic.yaml --sensing proximity \
    --seeds 10028:10029 --workers 1 --no-replays --out $OUT/realistic_10028_$A \
    --scenario-text "$X" >> $OUT/realistic_10028_$A.log 2>&1
  wait
done
# The pairing (reads the trial files, no run).
REC=$OUT/gen_sets_recorded
rm -rf $REC && mkdir -p $REC/trials
for s in ${S//,/ }; do
  for d in $GEN_SETS; do cp docs/results/$d/trials/proximity_${s}_*.json $REC/trials/ 2>/dev/null; done
done
.venv/bin/python docs/results/slow_close/same_trials.py $REC $OUT/gen_sets_off \
  > $OUT/recorded_vs_rerun.txt
.venv/bin/python docs/results/slow_close/by_draw.py $OUT/gen_sets_off $OUT/gen_sets_on \
  > $OUT/by_draw.txt
.venv/bin/drake-hand compare $OUT/gen_sets_off $OUT/gen_sets_on --json $OUT/compare.json \
  > $OUT/compare.txt
