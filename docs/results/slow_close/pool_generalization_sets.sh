#!/bin/bash
# The six generalization evaluation sets (10000-10179) pooled under the new default: each set's
# recorded trial files, with the draws the new close changes (gen_sets_probe_diff.txt) replaced
# by their new-close trials from run_generalization_sets.sh, and the trial files of any further
# set folders given as arguments; then drake-hand report over them (in POOL).
cd "$(dirname "$0")/../../.."
OUT=${OUT:-out/slow_close}
R=docs/results
POOL=${POOL:-$OUT/gen_sets_pooled}
S=$(tail -2 $OUT/gen_sets_probe_diff.txt | head -1 | sed 's/.*differ: //')
rm -rf $POOL && mkdir -p $POOL/trials
for d in step_success/generalization realistic_replication/generalization_second_set \
    generalization_third_set/third_set generalization_fourth_set/fourth_set \
    servo_current/eval_gen_base push_boost/evaluation/eval_gen_base; do
  cp $R/$d/trials/proximity_*.json $POOL/trials/
done
for s in ${S//,/ }; do rm $POOL/trials/proximity_${s}_*.json; done
cp $OUT/gen_sets_on/trials/proximity_*.json $POOL/trials/
for d in "$@"; do cp $d/trials/proximity_*.json $POOL/trials/; done
ls $POOL/trials | wc -l
.venv/bin/drake-hand report $POOL
