#!/bin/bash
# The six generalization evaluation sets (10000-10179) pooled under the new default: each set's
# recorded trial files, with the draws the new close changes (gen_sets_probe_diff.txt) replaced
# by their new-close trials from run_generalization_sets.sh, and the trial files of any further
# set folders given as arguments; then drake-hand report over them (in POOL).
cd "$(dirname "$0")/../../.."
OUT=${OUT:-out/slow_close}
source docs/results/slow_close/arms.sh
POOL=${POOL:-$OUT/gen_sets_pooled}
rm -rf $POOL && mkdir -p $POOL/trials
for d in $GEN_SETS; do cp docs/results/$d/trials/proximity_*.json $POOL/trials/; done
S=$(differing_draws gen_sets_probe)
for s in ${S//,/ }; do rm $POOL/trials/proximity_${s}_*.json; done
cp $OUT/gen_sets_on/trials/proximity_*.json $POOL/trials/
for d in "$@"; do cp $d/trials/proximity_*.json $POOL/trials/; done
ls $POOL/trials | wc -l
.venv/bin/drake-hand report $POOL
