#!/bin/bash
# Which of the README's reported evaluation trials the new close changes: the probe in both
# arms on the default scenario's evaluation seeds 10000-10149 in each world (approach and
# close only; it chooses nothing, it lists the trials whose close winds a finger).
cd "$(dirname "$0")/../../.."
OUT=${OUT:-out/slow_close}
source docs/results/slow_close/arms.sh
for B in default realistic; do
  GEN=0 BASE=diagrams/$B.yaml .venv/bin/python $P 10000:10150 $OUT/${B}_eval_probe_off.json "$OFF_P" > $OUT/${B}_eval_probe_off.log 2>&1 &
  GEN=0 BASE=diagrams/$B.yaml .venv/bin/python $P 10000:10150 $OUT/${B}_eval_probe_on.json > $OUT/${B}_eval_probe_on.log 2>&1
  wait
  .venv/bin/python docs/results/slow_close/probe_diff.py $OUT/${B}_eval_probe_off.json \
    $OUT/${B}_eval_probe_on.json > $OUT/${B}_eval_probe_diff.txt
done
